// The privileged scripted pilot (oracle_pilot.hpp): it reaches the goal on a static layout,
// passes a mover that a straight flight would hit, stays within the action limits, answers the
// same on the same episode; and its mover forecast matches the simulator's movers.
#include "test_util.hpp"

#include "oracle/mover_forecast.hpp"
#include "uav_sim/oracle_pilot.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

namespace uav_sim {
namespace {

const std::array<double, 4> kLimits{3.0, 1.0, 1.0, 1.0};

struct Flight {
  EpisodeOutcome outcome = EpisodeOutcome::kNone;
  int contacts = 0;
  bool within_limits = true;
  std::vector<std::array<double, 4>> actions;
};

// Flies the current episode of sim with the oracle (or, with pilot null, straight at the goal
// at full speed) until it ends or max_steps ran.
Flight flyOracle(Simulator& sim, OraclePilot* pilot, int max_steps = 600) {
  Flight f;
  if (pilot) pilot->beginEpisode(sim);
  for (int k = 0; k < max_steps; ++k) {
    std::array<double, 4> a{kLimits[0], 0.0, 0.0, 0.0};
    if (pilot) a = pilot->act(sim);
    for (size_t i = 0; i < 4; ++i) f.within_limits = f.within_limits && std::abs(a[i]) <= kLimits[i];
    f.actions.push_back(a);
    sim.setSetpoint(Setpoint{a[0], a[1], a[2], a[3]});
    const StepInfo& info = sim.step();
    f.contacts += info.collided ? 1 : 0;
    if (info.done()) {
      f.outcome = info.outcome;
      break;
    }
  }
  return f;
}

// A bare corridor with one mover sweeping the whole passable width across the straight line.
CustomEpisode oneMover() {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(1.5, 0.0, 1.5));
  ep.goal_m = Eigen::Vector3d(14.0, 0.0, 1.5);
  MovingObstacle m;
  m.x_m = 6.0;
  m.radius_m = 0.3;
  m.y_max_m = 0.5 * 4.0 - kMoverWallClearance_m - m.radius_m;
  m.y_min_m = -m.y_max_m;
  ep.layout.movers.push_back(m);
  return ep;
}

TEST(OraclePilot, ReachesTheGoalOnAStaticLayout) {
  const SimConfig config;
  OraclePilot pilot(config, kLimits);
  Simulator sim(config);
  sim.reset(3, 2000003);
  const Flight f = flyOracle(sim, &pilot);
  EXPECT_EQ(f.outcome, EpisodeOutcome::kReachedGoal);
  EXPECT_EQ(f.contacts, 0);
  EXPECT_TRUE(f.within_limits);
}

TEST(OraclePilot, PassesAMoverAStraightFlightHits) {
  const SimConfig config;
  OraclePilot pilot(config, kLimits);
  Simulator sim(config);
  int hit_seeds = 0;
  for (uint64_t seed = 1; seed <= 40 && hit_seeds < 3; ++seed) {
    sim.reset(oneMover(), seed);
    if (flyOracle(sim, nullptr, 100).contacts == 0) continue;  // the mover is out of the way of a straight flight
    ++hit_seeds;
    sim.reset(oneMover(), seed);
    const Flight f = flyOracle(sim, &pilot);
    EXPECT_EQ(f.outcome, EpisodeOutcome::kReachedGoal) << "seed " << seed;
    EXPECT_EQ(f.contacts, 0) << "seed " << seed;
    EXPECT_TRUE(f.within_limits) << "seed " << seed;
  }
  EXPECT_EQ(hit_seeds, 3);  // the scenario really blocks a naive pilot
}

TEST(OraclePilot, SameEpisodeSameActions) {
  const SimConfig config;
  OraclePilot a(config, kLimits), b(config, kLimits);
  Simulator sim(config);
  sim.reset(8, 2000008);
  const Flight fa = flyOracle(sim, &a, 80);
  sim.reset(8, 2000008);
  const Flight fb = flyOracle(sim, &b, 80);
  sim.reset(8, 2000008);
  const Flight fa2 = flyOracle(sim, &a, 80);  // the same pilot again: beginEpisode forgets the last one
  ASSERT_EQ(fa.actions.size(), 80u);
  EXPECT_EQ(fa.actions, fb.actions);
  EXPECT_EQ(fa.actions, fa2.actions);
  EXPECT_TRUE(fa.within_limits);
}

TEST(OraclePilot, AskingTwiceAtOneStateAnswersTheSame) {
  const SimConfig config;
  OraclePilot pilot(config, kLimits);
  Simulator sim(config);
  sim.reset(8, 2000008);
  pilot.beginEpisode(sim);
  for (int k = 0; k < 40; ++k) {
    const std::array<double, 4> a = pilot.act(sim);
    ASSERT_EQ(pilot.act(sim), a) << "step " << k;  // the consistency memory is per step, not per call
    sim.setSetpoint(Setpoint{a[0], a[1], a[2], a[3]});
    if (sim.step().done()) break;
  }
}

TEST(OraclePilot, ActionsStayWithinOtherLimits) {
  const SimConfig config;
  const std::array<double, 4> limits{1.5, 0.5, 0.4, 0.3};
  OraclePilot pilot(config, limits);
  Simulator sim(config);
  sim.reset(7, 11);
  pilot.beginEpisode(sim);
  for (int k = 0; k < 60; ++k) {
    const std::array<double, 4> a = pilot.act(sim);
    for (size_t i = 0; i < 4; ++i) ASSERT_LE(std::abs(a[i]), limits[i] + 1e-12) << "step " << k;
    sim.setSetpoint(Setpoint{a[0], a[1], a[2], a[3]});
    if (sim.step().done()) break;
  }
}

// Steps whose normalised lateral label changed by more than half its range.
int lateralJumps(const Flight& f) {
  int n = 0;
  for (size_t k = 1; k < f.actions.size(); ++k) {
    n += std::abs(f.actions[k][1] - f.actions[k - 1][1]) / kLimits[1] > 0.5 ? 1 : 0;
  }
  return n;
}

// A box straight ahead in the middle of a bare corridor: passing left and passing right score
// nearly the same. Without the consistency terms the lateral command flips between them (and
// between grid neighbours); with the defaults it does not, and the goal is still reached.
TEST(OraclePilot, ConsistentLabelsWhereTwoWaysScoreAlike) {
  const SimConfig config;
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(1.5, 0.0, 1.5));
  ep.goal_m = Eigen::Vector3d(12.0, 0.0, 1.5);
  ep.layout.obstacles.push_back(box(6.0, 0.0, 0.4, 0.6));
  OracleParams off;
  off.switch_cost = 0.0;
  off.switch_margin = 0.0;
  OraclePilot plain(config, kLimits, off), smooth(config, kLimits);
  Simulator sim(config);
  int plain_jumps = 0, smooth_jumps = 0;
  size_t smooth_steps = 0;
  for (const Eigen::Vector3d& start : {Eigen::Vector3d(1.5, 0.0, 1.5), Eigen::Vector3d(1.5, 0.02, 1.5)}) {
    ep.start_m = start;
    sim.reset(ep, 1);
    plain_jumps += lateralJumps(flyOracle(sim, &plain));
    sim.reset(ep, 1);
    const Flight f = flyOracle(sim, &smooth);
    EXPECT_EQ(f.outcome, EpisodeOutcome::kReachedGoal);
    EXPECT_EQ(f.contacts, 0);
    smooth_jumps += lateralJumps(f);
    smooth_steps += f.actions.size();
  }
  // On a real layout too (the one the static test flies).
  sim.reset(3, 2000003);
  plain_jumps += lateralJumps(flyOracle(sim, &plain));
  sim.reset(3, 2000003);
  const Flight f = flyOracle(sim, &smooth);
  EXPECT_EQ(f.outcome, EpisodeOutcome::kReachedGoal);
  smooth_jumps += lateralJumps(f);
  smooth_steps += f.actions.size();
  EXPECT_GE(plain_jumps, 5) << "the scenes should make the unsmoothed oracle chatter";
  EXPECT_LE(smooth_jumps * 3, plain_jumps) << "plain " << plain_jumps << " smooth " << smooth_jumps;
  EXPECT_LE(smooth_jumps, static_cast<int>(smooth_steps / 40)) << "over " << smooth_steps << " steps";
}

// Where two ways score alike, a label measured against the flown setpoint (switch_to_flown)
// keeps the side another pilot is taking; measured against the oracle's own last answer it
// keeps the oracle's side. The other pilot takes the side the oracle does not choose.
TEST(OraclePilot, SwitchToFlownKeepsTheFlownSide) {
  const SimConfig config;
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(1.5, 0.0, 1.5));
  ep.goal_m = Eigen::Vector3d(12.0, 0.0, 1.5);
  ep.layout.obstacles.push_back(box(6.0, 0.0, 0.4, 0.6));
  Simulator sim(config);
  OracleParams to_flown;
  to_flown.switch_to_flown = true;
  OraclePilot own(config, kLimits), flown(config, kLimits, to_flown);
  sim.reset(ep, 1);
  const Flight first = flyOracle(sim, &own, 20);
  double side = 0.0;
  for (const auto& a : first.actions) side += a[1];
  ASSERT_NE(side, 0.0);
  const double other = side > 0.0 ? -0.5 : 0.5;  // the other pilot's vy (m/s)
  auto agreeing = [&](OraclePilot& pilot) {
    sim.reset(ep, 1);
    pilot.beginEpisode(sim);
    int n = 0;
    for (int k = 0; k < 20; ++k) {
      const auto label = pilot.act(sim);
      n += label[1] * other > 0.0 ? 1 : 0;
      const std::array<double, 4> sp{1.0, other, 0.0, 0.0};
      pilot.flew(sim, sp);
      sim.setSetpoint(Setpoint{sp[0], sp[1], sp[2], sp[3]});
      if (sim.step().done()) break;
    }
    return n;
  };
  const int n_own = agreeing(own), n_flown = agreeing(flown);
  // Measured: 0 and 19 of 20.
  EXPECT_LE(n_own, 5);
  EXPECT_GE(n_flown, 15);
}

// With movers_from_scan the oracle knows a mover only once a scan return lies on it: while the
// mover is beyond the lidar's range it flies as in the same corridor without the mover (the
// ground-truth oracle does not), and it still passes the mover a straight flight hits.
TEST(OraclePilot, MoversFromScanPlansAroundSightedMoversOnly) {
  const SimConfig config;
  CustomEpisode ep = oneMover();
  ep.layout.movers[0].x_m = 9.0;  // 7.5 m ahead of the start: out of the lidar's 5 m
  CustomEpisode bare = ep;
  bare.layout.movers.clear();
  OracleParams from_scan;
  from_scan.movers_from_scan = true;
  OraclePilot truth(config, kLimits), sighted(config, kLimits, from_scan), blind(config, kLimits, from_scan);
  Simulator sim(config), sim_truth(config), sim_bare(config);
  int hit_seeds = 0, truth_differs = 0;
  for (uint64_t seed = 1; seed <= 40 && hit_seeds < 3; ++seed) {
    sim.reset(ep, seed);
    if (flyOracle(sim, nullptr, 100).contacts == 0) continue;
    ++hit_seeds;
    sim.reset(ep, seed);
    sim_truth.reset(ep, seed);
    sim_bare.reset(bare, seed);
    sighted.beginEpisode(sim);
    truth.beginEpisode(sim_truth);
    blind.beginEpisode(sim_bare);
    int unseen_steps = 0;
    for (int k = 0; k < 200; ++k) {
      const double gap = (sim.state().position_m.head<2>() - sim.moverPositions_m()[0]).norm() - ep.layout.movers[0].radius_m;
      if (gap <= sim.scan().range_max_m + 0.1) break;
      const auto a = sighted.act(sim);
      ASSERT_EQ(a, blind.act(sim_bare)) << "seed " << seed << " step " << k;
      truth_differs += a != truth.act(sim_truth) ? 1 : 0;
      ++unseen_steps;
      for (Simulator* s : {&sim, &sim_truth, &sim_bare}) s->setSetpoint(Setpoint{a[0], a[1], a[2], a[3]});
      sim.step();
      sim_truth.step();
      sim_bare.step();
    }
    EXPECT_GT(unseen_steps, 5) << "seed " << seed;
    sim.reset(ep, seed);
    const Flight f = flyOracle(sim, &sighted);
    EXPECT_EQ(f.outcome, EpisodeOutcome::kReachedGoal) << "seed " << seed;
    EXPECT_EQ(f.contacts, 0) << "seed " << seed;
  }
  EXPECT_EQ(hit_seeds, 3);
  EXPECT_GT(truth_differs, 0) << "the ground-truth oracle should plan around the mover before it is in range";
}

// mover_memory_s = 0 keeps in the plans only the movers the current scan sees: behind the
// static obstacles of the dynamic layouts some are hidden for a while, so the answers depart
// from the remembering oracle's at some steps; on an episode's first step the two agree.
TEST(OraclePilot, MoverMemoryZeroForgetsHiddenMovers) {
  const SimConfig config;
  OracleParams remember, forget;
  remember.movers_from_scan = forget.movers_from_scan = true;
  forget.mover_memory_s = 0.0;
  OraclePilot a(config, kLimits, remember), b(config, kLimits, forget);
  Simulator sim(config);
  int differ = 0, steps = 0;
  for (int layout = 6; layout < 12; ++layout) {
    sim.reset(layout, 7000000 + layout);
    a.beginEpisode(sim);
    b.beginEpisode(sim);
    for (int k = 0; k < 200; ++k) {
      const auto u = a.act(sim), v = b.act(sim);
      if (k == 0) {
        EXPECT_EQ(u, v) << "layout " << layout;
      }
      differ += u != v ? 1 : 0;
      ++steps;
      sim.setSetpoint(Setpoint{u[0], u[1], u[2], u[3]});
      if (sim.step().done()) break;
    }
  }
  EXPECT_GT(differ, 0) << "over " << steps << " steps";
}

TEST(MoverForecast, MatchesTheSimulatorsMovers) {
  Simulator sim(SimConfig{});
  sim.reset(9, 5);
  oracle::MoverForecast forecast;
  forecast.begin(sim.layout().movers, sim.config().world.moving_obstacle_speed_mps);
  forecast.observe(sim.moverPositions_m(), sim.time_s());
  EXPECT_FALSE(forecast.directionsKnown());
  EXPECT_EQ(forecast.tracks().size(), 2 * sim.layout().movers.size());  // both directions
  fly(sim, Setpoint{}, 1);
  forecast.observe(sim.moverPositions_m(), sim.time_s());
  forecast.observe(sim.moverPositions_m(), sim.time_s());  // same time: no change
  ASSERT_TRUE(forecast.directionsKnown());
  const int steps = 80;  // 4 s: every mover bounces at least once
  std::vector<double> ys;
  forecast.forecast(1.0 / sim.config().control_rate_hz, steps, ys);
  for (int k = 1; k <= steps; ++k) {
    fly(sim, Setpoint{}, 1);
    const auto p = sim.moverPositions_m();
    for (size_t i = 0; i < p.size(); ++i) {
      EXPECT_NEAR(ys[i * (steps + 1) + static_cast<size_t>(k)], p[i].y(), 1e-9) << "mover " << i << " step " << k;
    }
  }
}

TEST(MoverForecast, BounceRule) {
  double v = 0.0;
  EXPECT_NEAR(oracle::bounceY(0.5, 1.0, -1.0, 1.0, 0.25, &v), 0.75, 1e-12);
  EXPECT_GT(v, 0.0);
  EXPECT_NEAR(oracle::bounceY(0.5, 1.0, -1.0, 1.0, 1.0, &v), 0.5, 1e-12);  // up to 1, back to 0.5
  EXPECT_LT(v, 0.0);
  EXPECT_NEAR(oracle::bounceY(0.5, -1.0, -1.0, 1.0, 2.0, &v), -0.5, 1e-12);  // down to -1, back up
  EXPECT_GT(v, 0.0);
  EXPECT_NEAR(oracle::bounceY(0.5, 1.0, -1.0, 1.0, 4.0, &v), 0.5, 1e-12);  // one full period
  EXPECT_GT(v, 0.0);
}

}  // namespace
}  // namespace uav_sim

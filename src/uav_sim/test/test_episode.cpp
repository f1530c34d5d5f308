// Episode rules and rewards (termination, truncation, reward terms) and determinism, for the
// Simulator and the BatchSimulator.
#include "test_util.hpp"

#include "uav_sim/batch_simulator.hpp"
#include "uav_sim/reward.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <stdexcept>

namespace uav_sim {
namespace {

bool sameBits(const VehicleState& a, const VehicleState& b) {
  return std::memcmp(a.position_m.data(), b.position_m.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.orientation.coeffs().data(), b.orientation.coeffs().data(), sizeof(double) * 4) == 0 &&
         std::memcmp(a.linear_velocity_body_mps.data(), b.linear_velocity_body_mps.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.angular_velocity_body_radps.data(), b.angular_velocity_body_radps.data(), sizeof(double) * 3) == 0;
}

bool sameScan(const LidarScan& a, const LidarScan& b) {
  return std::memcmp(a.ranges_m.data(), b.ranges_m.data(), sizeof(float) * kNumBeams) == 0;
}

Setpoint wander(int k) {
  return Setpoint{1.5 + std::sin(0.1 * k), 0.8 * std::sin(0.23 * k), 0.3 * std::cos(0.17 * k), 0.6 * std::sin(0.05 * k)};
}

TEST(Episode, LeavingThroughTheStartEndIsOutOfBounds) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 41);
  StepInfo last;
  for (int k = 0; k < 100 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{-1.0, 0.0, 0.0, 0.0});
    last = sim.step();
  }
  EXPECT_TRUE(last.out_of_bounds);
  EXPECT_EQ(last.outcome, EpisodeOutcome::kOutBack);
  EXPECT_TRUE(last.terminated);
  EXPECT_FALSE(last.crashed);
  EXPECT_FALSE(last.truncated);
  EXPECT_LT(sim.state().position_m.x(), 0.05);
  EXPECT_EQ(last.reward.goal, sim.config().reward.crash_penalty);
}

TEST(Episode, ClimbingAboveTheRoofIsOutOfBounds) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 42);
  StepInfo last;
  for (int k = 0; k < 200 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{0.0, 0.0, 1.0, 0.0});
    last = sim.step();
  }
  EXPECT_TRUE(last.out_of_bounds);
  EXPECT_EQ(last.outcome, EpisodeOutcome::kOutRoof);
  EXPECT_GT(sim.state().position_m.z(), 5.0);
  EXPECT_LT(sim.state().position_m.z(), 5.1);
  EXPECT_EQ(last.reward.goal, sim.config().reward.crash_penalty);
  EXPECT_EQ(last.reward.collision, 0.0);
}

TEST(Episode, LeavingThroughTheFarEndIsOutFront) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(28.0, 0.0, 1.5));
  ep.goal_m = Eigen::Vector3d(15.0, 0.0, 1.5);  // behind: the vehicle flies away from it
  Simulator sim(SimConfig{});
  sim.reset(ep, 46);
  StepInfo last;
  for (int k = 0; k < 100 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{1.0, 0.0, 0.0, 0.0});
    last = sim.step();
  }
  EXPECT_EQ(last.outcome, EpisodeOutcome::kOutFront);
  EXPECT_TRUE(last.out_of_bounds && last.terminated && !last.crashed);
  EXPECT_GT(sim.state().position_m.x(), 30.0);
}

TEST(Episode, BeingOutsideTheSideWallsIsOutSide) {
  // Only tunnelling through a wall gets there; placed outside the wall, clear of it.
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 47);
  VehicleState s = sim.state();
  s.position_m = Eigen::Vector3d(10.0, 2.8, 1.5);
  sim.placeVehicle(s);
  sim.setSetpoint(Setpoint{});
  const StepInfo& info = sim.step();
  EXPECT_EQ(info.outcome, EpisodeOutcome::kOutSide);
  EXPECT_TRUE(info.out_of_bounds);
  EXPECT_FALSE(info.in_contact);
  EXPECT_STREQ(outcomeName(info.outcome), "out_side");
}

TEST(Episode, OutcomeNamesAndFamilies) {
  EXPECT_STREQ(outcomeName(EpisodeOutcome::kReachedGoal), "success");
  EXPECT_STREQ(outcomeName(EpisodeOutcome::kTimeout), "timeout");
  EXPECT_STREQ(outcomeName(static_cast<EpisodeOutcome>(kNumEpisodeOutcomes)), "invalid");
  int crashes = 0, outs = 0;
  for (int i = 0; i < kNumEpisodeOutcomes; ++i) {
    crashes += isCrash(static_cast<EpisodeOutcome>(i));
    outs += isOutOfBounds(static_cast<EpisodeOutcome>(i));
  }
  EXPECT_EQ(crashes, 4);
  EXPECT_EQ(outs, 4);
}

TEST(Episode, ReachingTheGoalTerminatesWithGoalRewardAndZeroTerminalPotential) {
  CustomEpisode ep = emptyCorridor();
  ep.goal_m = Eigen::Vector3d(4.0, 0.0, 1.5);
  SimConfig config;
  config.reward.progress_mode = 1;
  Simulator sim(config);
  sim.reset(ep, 43);
  StepInfo last;
  for (int k = 0; k < 200 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{1.0, 0.0, 0.0, 0.0});
    last = sim.step();
  }
  ASSERT_TRUE(last.reached_goal);
  EXPECT_EQ(last.outcome, EpisodeOutcome::kReachedGoal);
  EXPECT_TRUE(last.terminated);
  EXPECT_FALSE(last.crashed || last.out_of_bounds || last.truncated);
  EXPECT_EQ(last.reward.goal, sim.config().reward.goal_reward);
  EXPECT_LE((sim.state().position_m - ep.goal_m).norm(), 0.3 + 0.06);  // checked every substep
  // Potential 0 at the terminal state: progress = k * d_{t-1}, which is positive and < k * (0.3 + one step).
  EXPECT_GT(last.reward.progress, 0.0);
  EXPECT_LT(last.reward.progress, sim.config().reward.progress_coeff * 0.45);
}

// Flies ahead at 1 m/s from a reset of `ep` until the episode ends (at most 200 steps) and checks
// every step's progress term against expected(d_{t-1}, d_t), the 3-D distances to the goal.
struct GoalFlight {
  double start_d = 0.0, last_d = 0.0, sum_progress = 0.0;
  StepInfo last;
};
GoalFlight flyAhead(const SimConfig& config, const CustomEpisode& ep, uint64_t seed,
                    const std::function<double(double, double)>& expected) {
  Simulator sim(config);
  sim.reset(ep, seed);
  GoalFlight f;
  f.start_d = f.last_d = (sim.state().position_m - ep.goal_m).norm();
  for (int k = 0; k < 200 && !f.last.done(); ++k) {
    sim.setSetpoint(Setpoint{1.0, 0.0, 0.0, 0.0});
    f.last = sim.step();
    const double d = (sim.state().position_m - ep.goal_m).norm();
    EXPECT_NEAR(f.last.reward.progress, expected(f.last_d, d), 1e-9);
    f.sum_progress += f.last.reward.progress;
    f.last_d = d;
  }
  return f;
}

TEST(Episode, DistanceProgressUsesTheRealDistanceAtTheTerminalStep) {
  CustomEpisode ep = emptyCorridor();
  ep.goal_m = Eigen::Vector3d(4.0, 0.0, 1.5);
  const SimConfig config;  // progress_mode 0 is the default
  const double k = config.reward.progress_coeff;
  const GoalFlight f = flyAhead(config, ep, 43, [k](double prev_d, double d) { return k * (prev_d - d); });
  ASSERT_TRUE(f.last.reached_goal);
  // Telescopes to k * (d_0 - d_T): no windfall at the terminal step.
  EXPECT_NEAR(f.sum_progress, k * (f.start_d - f.last_d), 1e-6);
  EXPECT_LT(f.last.reward.progress, k * 0.15);
}

// Flies `steps` control steps at `sp` from a reset of the empty corridor and checks every step's
// progress term: k (d_{t-1} - d_t) minus cost(position), d as progressDistance measures it.
// Returns the largest height error |z - z_goal| flown.
double checkProgressTerm(const SimConfig& config, uint64_t seed, const Setpoint& sp, int steps,
                         const std::function<double(const Eigen::Vector3d&)>& cost) {
  const CustomEpisode ep = emptyCorridor();
  Simulator sim(config);
  sim.reset(ep, seed);
  double prev_d = progressDistance(config.reward, sim.state().position_m - ep.goal_m);
  double max_error = 0.0;
  for (int k = 0; k < steps; ++k) {
    sim.setSetpoint(sp);
    const StepInfo& last = sim.step();
    const Eigen::Vector3d p = sim.state().position_m;
    const double d = progressDistance(config.reward, p - ep.goal_m);
    EXPECT_NEAR(last.reward.progress, config.reward.progress_coeff * (prev_d - d) - cost(p), 1e-9);
    prev_d = d;
    max_error = std::max(max_error, std::abs(p.z() - ep.goal_m.z()));
  }
  return max_error;
}

TEST(Episode, TimeCostIsChargedEveryStepInTheProgressTerm) {
  SimConfig config;
  config.reward.progress_time_cost = 0.5;
  // Hovering is no longer free.
  checkProgressTerm(config, 44, Setpoint{0.0, 0.0, 0.0, 0.0}, 20, [](const Eigen::Vector3d&) { return 0.5; });
}

TEST(Episode, AltitudeCostIsChargedPerMetreOfHeightError) {
  SimConfig config;
  config.reward.altitude_cost = 2.0;
  const double goal_z = emptyCorridor().goal_m.z();
  // Climb away from the goal's height.
  const double max_error = checkProgressTerm(config, 45, Setpoint{0.0, 0.0, 1.0, 0.0}, 30,
                                             [&](const Eigen::Vector3d& p) { return 2.0 * std::abs(p.z() - goal_z); });
  EXPECT_GT(max_error, 0.5);  // the climb happened, so the cost was exercised
}

TEST(Episode, LateralCostIsChargedPerMetreOfSidewaysError) {
  SimConfig config;
  config.reward.lateral_cost = 0.7;
  const double goal_y = emptyCorridor().goal_m.y();
  // Slide sideways: the cost follows |y - y_goal| step by step.
  checkProgressTerm(config, 48, Setpoint{0.0, 1.0, 0.0, 0.0}, 30,
                    [&](const Eigen::Vector3d& p) { return 0.7 * std::abs(p.y() - goal_y); });
  config.reward.lateral_cost = -0.1;
  EXPECT_THROW(Simulator sim(config), std::invalid_argument);
}

TEST(Episode, CorridorDistanceWeighsTheSidewaysAndHeightError) {
  RewardParams p;
  p.progress_mode = 2;
  p.progress_lateral_weight = 3.0;
  EXPECT_NEAR(progressDistance(p, Eigen::Vector3d(-20.0, 0.3, -0.4)), 20.0 + 3.0 * 0.5, 1e-12);
  p.progress_mode = 0;
  EXPECT_NEAR(progressDistance(p, Eigen::Vector3d(-20.0, 0.3, -0.4)), std::sqrt(400.25), 1e-12);

  SimConfig config;
  config.reward.progress_mode = 2;
  checkProgressTerm(config, 46, Setpoint{1.0, 0.5, 0.5, 0.0}, 20, [](const Eigen::Vector3d&) { return 0.0; });
}

TEST(Episode, GoalShapingPaysThePotentialDifferenceNearTheGoal) {
  SimConfig config;
  config.reward.goal_shaping_coeff = 100.0;
  config.reward.goal_shaping_width_m = 0.5;
  CustomEpisode ep = emptyCorridor();
  ep.goal_m = ep.start_m + Eigen::Vector3d(1.5, 0.0, 0.0);
  const double k = config.reward.progress_coeff;
  const auto phi = [](double d) { return 100.0 * std::exp(-(d / 0.5) * (d / 0.5)); };
  for (const double d : {0.0, 0.3, 1.0}) EXPECT_NEAR(goalShapingPotential(config.reward, d), phi(d), 1e-12);
  const GoalFlight f =
      flyAhead(config, ep, 47, [&](double prev_d, double d) { return k * (prev_d - d) + phi(d) - phi(prev_d); });
  ASSERT_TRUE(f.last.reached_goal);
  // Telescopes: the shaping adds phi(d_T) - phi(d_0), most of c, to the flight into the goal.
  EXPECT_NEAR(f.sum_progress, k * (f.start_d - f.last_d) + phi(f.last_d) - phi(f.start_d), 1e-6);
  EXPECT_GT(phi(f.last_d) - phi(f.start_d), 60.0);
}

TEST(Episode, InvalidGoalShapingIsRefused) {
  SimConfig config;
  config.reward.goal_shaping_coeff = -1.0;
  EXPECT_THROW(Simulator sim(config), std::invalid_argument);
  config.reward.goal_shaping_coeff = 1.0;
  config.reward.goal_shaping_width_m = 0.0;
  EXPECT_THROW(Simulator sim(config), std::invalid_argument);
}

TEST(Episode, NegativeAltitudeCostIsRefused) {
  SimConfig config;
  config.reward.altitude_cost = -1.0;
  EXPECT_THROW(Simulator sim(config), std::invalid_argument);
}

TEST(Episode, InvalidProgressModeIsRefused) {
  SimConfig config;
  config.reward.progress_mode = 3;
  EXPECT_THROW(Simulator sim(config), std::invalid_argument);
}

TEST(Episode, TruncatesAtTmaxWithoutTerminating) {
  SimConfig config;
  config.reward.t_max_steps = 25;
  Simulator sim(config);
  sim.reset(emptyCorridor(), 44);
  for (int k = 1; k < 25; ++k) {
    sim.setSetpoint(Setpoint{});
    const StepInfo& info = sim.step();
    ASSERT_FALSE(info.done()) << "step " << k;
    ASSERT_EQ(info.step, static_cast<uint32_t>(k));
    ASSERT_EQ(info.outcome, EpisodeOutcome::kNone);
  }
  sim.setSetpoint(Setpoint{});
  const StepInfo& info = sim.step();
  EXPECT_EQ(info.step, 25u);
  EXPECT_TRUE(info.truncated);
  EXPECT_FALSE(info.terminated);
  EXPECT_EQ(info.outcome, EpisodeOutcome::kTimeout);
  EXPECT_THROW(sim.step(), std::logic_error);
}

TEST(Episode, RewardTermsFollowTheirDefinitions) {
  SimConfig config;
  config.reward.progress_mode = 1;  // the potential form; the distance form is checked above
  Simulator sim(config);
  const EpisodeStart start = sim.reset(1, 45);
  Eigen::Vector3d prev_v = Eigen::Vector3d::Zero();
  double prev_d = (start.goal_m - start.start_m).norm();
  for (int k = 0; k < 30; ++k) {
    sim.setSetpoint(Setpoint{1.0, 0.4 * std::sin(0.3 * k), 0.0, 0.0});
    const StepInfo& info = sim.step();
    ASSERT_FALSE(info.done());
    const VehicleState s = sim.state();
    const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
    const double roll = std::atan2(r(2, 1), r(2, 2)), pitch = -std::asin(r(2, 0));
    const Eigen::Vector3d v = worldVelocity(s);
    const double d = (start.goal_m - s.position_m).norm();
    const RewardParams& p = config.reward;
    EXPECT_NEAR(info.reward.stability, -p.stability_coeff * (roll * roll + pitch * pitch), 1e-9);
    EXPECT_NEAR(info.reward.smoothness, -p.smoothness_coeff * (v - prev_v).norm(), 1e-9);
    EXPECT_NEAR(info.reward.progress, p.progress_coeff * (prev_d - p.gamma * d), 1e-9);
    EXPECT_EQ(info.reward.goal, 0.0);
    EXPECT_EQ(info.reward.collision, 0.0);
    EXPECT_NEAR(info.reward.total(), info.reward.stability + info.reward.smoothness + info.reward.progress, 1e-12);
    prev_v = v;
    prev_d = d;
  }
}

TEST(Episode, StartAndGoalAreJitteredPerSeedWithinTheClearZone) {
  Simulator sim(SimConfig{});
  const EpisodeStart a = sim.reset(2, 1), b = sim.reset(2, 2), a2 = sim.reset(2, 1);
  EXPECT_NE(a.start_m.y(), b.start_m.y());
  EXPECT_EQ(a.start_m, a2.start_m);
  EXPECT_EQ(a.goal_m, a2.goal_m);
  for (const EpisodeStart& e : {a, b}) {
    EXPECT_EQ(e.start_m.x(), 1.5);
    EXPECT_EQ(e.goal_m.x(), 28.5);
    EXPECT_LE(std::abs(e.start_m.y()), kEndpointJitterY_m);
    EXPECT_LE(std::abs(e.goal_m.y()), kEndpointJitterY_m);
    EXPECT_EQ(e.start_yaw_rad, 0.0);
  }
  EXPECT_EQ(a2.episode_id, a.episode_id + 2);
}

TEST(Determinism, SameLayoutSeedAndActionsGiveBitIdenticalStatesAndScans) {
  Simulator a(SimConfig{}), b(SimConfig{});
  a.reset(9, 1234);  // dynamic layout: movers included
  // b first runs an unrelated episode: a reset must leave nothing behind.
  b.reset(4, 77);
  fly(b, Setpoint{2.0, 0.5, 0.2, 0.3}, 50);
  b.reset(9, 1234);
  ASSERT_TRUE(sameScan(a.scan(), b.scan()));
  for (int k = 0; k < 300; ++k) {
    a.setSetpoint(wander(k));
    b.setSetpoint(wander(k));
    const StepInfo ia = a.step(), ib = b.step();
    ASSERT_TRUE(sameBits(a.state(), b.state())) << "step " << k;
    ASSERT_TRUE(sameScan(a.scan(), b.scan())) << "step " << k;
    ASSERT_EQ(std::memcmp(&ia.reward, &ib.reward, sizeof(RewardTerms)), 0);
    ASSERT_EQ(ia.done(), ib.done());
    if (ia.done()) break;
  }
}

TEST(Determinism, ADifferentSeedChangesTheNoise) {
  Simulator a(SimConfig{}), b(SimConfig{});
  a.reset(emptyCorridor(), 1);
  b.reset(emptyCorridor(), 2);
  EXPECT_TRUE(sameBits(a.state(), b.state()));
  EXPECT_FALSE(sameScan(a.scan(), b.scan()));
}

TEST(Batch, AutoResetKeepsTheTerminalObservationThenStartsTheNextEpisode) {
  SimConfig config;
  config.reward.t_max_steps = 5;
  const int n = 3;
  BatchSimulator batch(config, n, {0, 7}, 100);
  ASSERT_EQ(batch.size(), n);
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(batch.wasReset(i));
    EXPECT_EQ(batch.env(i).episode().seed, 100u + i);
    EXPECT_EQ(batch.env(i).episode().layout_id, i % 2 == 0 ? 0 : 7);
  }
  BatchSimulator::Actions actions = BatchSimulator::Actions::Zero(n, 4);
  actions.col(0).setConstant(1.0);
  for (int k = 0; k < 5; ++k) batch.step(actions);
  for (int i = 0; i < n; ++i) {
    EXPECT_FALSE(batch.wasReset(i));
    EXPECT_TRUE(batch.env(i).lastStep().truncated);  // terminal observation still in place
    EXPECT_EQ(batch.env(i).lastStep().step, 5u);
  }
  const LidarScan terminal_scan = batch.env(0).scan();
  batch.step(actions);
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(batch.wasReset(i));
    EXPECT_EQ(batch.env(i).lastStep().step, 0u);
    EXPECT_EQ(batch.env(i).episode().seed, 100u + i + n);
    EXPECT_EQ(batch.env(i).episode().layout_id, i % 2 == 0 ? 7 : 0);
  }
  EXPECT_FALSE(sameScan(terminal_scan, batch.env(0).scan()));
}

TEST(Batch, EachEnvironmentMatchesAStandaloneSimulatorBitForBit) {
  const int n = 4;
  BatchSimulator batch(SimConfig{}, n, {1, 8, 103}, 555);
  Simulator solo(SimConfig{});
  solo.reset(8, 556);  // env 1: layouts[(1 + 0) % 3], seed base + 1
  BatchSimulator::Actions actions(n, 4);
  for (int k = 0; k < 120; ++k) {
    for (int i = 0; i < n; ++i) {
      const Setpoint s = wander(k + 10 * i);
      actions.row(i) << s.vx_mps, s.vy_mps, s.vz_mps, s.yaw_rate_radps;
    }
    batch.step(actions);
    if (batch.wasReset(1)) break;
    const Setpoint s = wander(k + 10);
    solo.setSetpoint(s);
    solo.step();
    ASSERT_TRUE(sameBits(solo.state(), batch.env(1).state())) << "step " << k;
    ASSERT_TRUE(sameScan(solo.scan(), batch.env(1).scan())) << "step " << k;
  }
}

TEST(Batch, AFixedListFliesEachEpisodeOnceThenTheEnvsGoIdle) {
  SimConfig config;
  config.reward.t_max_steps = 4;
  const std::vector<EpisodeSpec> list = {{0, 10}, {7, 11}, {101, 12}, {2, 13}, {0, 14}};
  const int n = 2;
  BatchSimulator batch(config, n, list);
  std::vector<int> flown;  // list indices in the order episodes started
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(batch.wasReset(i));
    flown.push_back(batch.episodeIndex(i));
  }
  BatchSimulator::Actions actions = BatchSimulator::Actions::Zero(n, 4);
  int ticks = 0;
  for (; !batch.allIdle() && ticks < 100; ++ticks) {
    batch.step(actions);
    for (int i = 0; i < n; ++i) {
      if (!batch.wasReset(i)) continue;
      const int j = batch.episodeIndex(i);
      flown.push_back(j);
      EXPECT_EQ(batch.env(i).episode().layout_id, list[static_cast<size_t>(j)].layout_id);
      EXPECT_EQ(batch.env(i).episode().seed, list[static_cast<size_t>(j)].seed);
    }
  }
  EXPECT_EQ(flown, (std::vector<int>{0, 1, 2, 3, 4}));
  // 3 episodes on env 0 (0, 2, 4), 2 on env 1: 3 x (4 steps + 1 reset tick) ends it.
  EXPECT_EQ(ticks, 15);
  EXPECT_TRUE(batch.idle(1));
  EXPECT_EQ(batch.env(0).episode().seed, 14u);
  EXPECT_TRUE(batch.env(0).lastStep().truncated);  // the last terminal observation stays
}

TEST(Batch, MoreEnvsThanListedEpisodesLeavesTheRestIdleFromTheStart) {
  BatchSimulator batch(SimConfig{}, 3, std::vector<EpisodeSpec>{{1, 5}});
  EXPECT_FALSE(batch.idle(0));
  EXPECT_TRUE(batch.idle(1) && batch.idle(2));
  EXPECT_FALSE(batch.wasReset(1));
  EXPECT_EQ(batch.episodeIndex(1), -1);
  EXPECT_THROW(BatchSimulator(SimConfig{}, 2, std::vector<EpisodeSpec>{}), std::invalid_argument);
  EXPECT_THROW(BatchSimulator(SimConfig{}, 2, std::vector<EpisodeSpec>{{12, 1}}), std::invalid_argument);
}

TEST(Batch, RejectsAWrongNumberOfActionRows) {
  BatchSimulator batch(SimConfig{}, 2, {0}, 1);
  EXPECT_THROW(batch.step(BatchSimulator::Actions::Zero(3, 4)), std::invalid_argument);
  EXPECT_THROW(BatchSimulator(SimConfig{}, 2, {12}, 1), std::invalid_argument);
}

}  // namespace
}  // namespace uav_sim

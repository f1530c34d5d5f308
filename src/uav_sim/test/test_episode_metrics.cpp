// EpisodeMetrics: eq. 19 curvature on analytic paths (circle, line, hover), path length and
// efficiency, and the sums of a real simulated episode.
#include "test_util.hpp"

#include "uav_sim/episode_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace uav_sim {
namespace {

constexpr double kPeriod_s = 0.05;

VehicleState at(const Eigen::Vector3d& p, const Eigen::Vector3d& v_world, double yaw = 0.0) {
  VehicleState s;
  s.position_m = p;
  s.orientation = rpy(0.0, 0.0, yaw);
  s.linear_velocity_body_mps = s.orientation.inverse() * v_world;
  return s;
}

EpisodeStart startAt(const Eigen::Vector3d& start, const Eigen::Vector3d& goal) {
  EpisodeStart e;
  e.layout_id = 3;
  e.seed = 99;
  e.start_m = start;
  e.goal_m = goal;
  return e;
}

StepInfo stepNumber(uint32_t k, EpisodeOutcome outcome = EpisodeOutcome::kNone) {
  StepInfo info;
  info.step = k;
  info.outcome = outcome;
  return info;
}

TEST(EpisodeMetrics, ClosestApproachIsTheSmallestGoalDistanceOfAPassThatMisses) {
  // A straight pass 0.5 m beside a goal 5 m ahead: closest 0.5 m, though the flight ends 3 m past.
  const Eigen::Vector3d goal(5.0, 0.5, 1.5);
  EpisodeMetrics m;
  m.begin(startAt(Eigen::Vector3d(0, 0, 1.5), goal), at(Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(2, 0, 0)),
          kPeriod_s);
  EXPECT_NEAR(m.summary().closest_goal_m, (Eigen::Vector3d(0, 0, 1.5) - goal).norm(), 1e-9);
  for (int k = 1; k <= 80; ++k) {
    m.addStep(stepNumber(k), at(Eigen::Vector3d(0.1 * k, 0, 1.5), Eigen::Vector3d(2, 0, 0)));
  }
  EXPECT_NEAR(m.summary().closest_goal_m, 0.5, 1e-9);
  EXPECT_GT((m.summary().end_m - goal).norm(), 3.0);
}

TEST(EpisodeMetrics, ACircleOfRadiusTwoHasCurvatureOneHalfPerStep) {
  const double radius = 2.0, speed = 1.0, omega = speed / radius;
  auto circle = [&](int k) {
    const double th = omega * kPeriod_s * k;
    // Yawed with the path: the body-frame velocity is rotated back to world by the metrics.
    return at(Eigen::Vector3d(radius * std::sin(th), radius * (1.0 - std::cos(th)), 1.5),
              Eigen::Vector3d(speed * std::cos(th), speed * std::sin(th), 0.0), th);
  };
  EpisodeMetrics m;
  // The first step's velocity change is the circle's too: start already moving along it.
  m.begin(startAt(Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(10, 0, 1.5)), circle(0), kPeriod_s);
  const int steps = 200;
  for (int k = 1; k <= steps; ++k) m.addStep(stepNumber(static_cast<uint32_t>(k)), circle(k));
  const EpisodeSummary& s = m.summary();
  // Backward difference over an arc of dtheta = 0.025 rad: sin(dtheta) / (v dt) = 0.49997 1/m.
  EXPECT_NEAR(s.smoothness_per_m / steps, 1.0 / radius, 1e-4);
  // Chords of the arc: 2 R sin(dtheta / 2) per step.
  EXPECT_NEAR(s.path_length_m, steps * 2.0 * radius * std::sin(0.5 * omega * kPeriod_s), 1e-9);
  EXPECT_EQ(s.steps, 200u);
  EXPECT_EQ(s.layout_id, 3);
  EXPECT_EQ(s.seed, 99u);
}

TEST(EpisodeMetrics, AStraightSuccessfulFlightHasNoCurvatureAndEfficiencyFromStartGoalDistance) {
  EpisodeMetrics m;
  const Eigen::Vector3d start(1.5, 0.0, 1.5), goal(11.5, 0.0, 1.5);
  const Eigen::Vector3d v(2.0, 0.0, 0.0);
  m.begin(startAt(start, goal), at(start, Eigen::Vector3d::Zero()), kPeriod_s);
  const int steps = 97;  // 9.7 m flown, 0.3 m short of the goal
  for (int k = 1; k <= steps; ++k) {
    m.addStep(stepNumber(static_cast<uint32_t>(k), k == steps ? EpisodeOutcome::kReachedGoal : EpisodeOutcome::kNone),
              at(start + v * kPeriod_s * k, v));
  }
  const EpisodeSummary& s = m.summary();
  EXPECT_EQ(s.smoothness_per_m, 0.0);
  EXPECT_NEAR(s.path_length_m, 9.7, 1e-9);
  EXPECT_NEAR(s.pathEfficiency(), 10.0 / 9.7, 1e-9);
  EXPECT_EQ(s.outcome, EpisodeOutcome::kReachedGoal);
  EXPECT_NEAR(s.end_m.x(), 11.2, 1e-9);
}

TEST(EpisodeMetrics, EfficiencyIsUndefinedWithoutSuccessAndSlowStepsAddNoCurvature) {
  EpisodeMetrics m;
  const Eigen::Vector3d start(1.5, 0.0, 1.5);
  m.begin(startAt(start, Eigen::Vector3d(28.5, 0, 1.5)), at(start, Eigen::Vector3d::Zero()), kPeriod_s);
  // A hover that wobbles at 5 cm/s in alternating directions: below kMinCurvatureSpeed_mps.
  for (int k = 1; k <= 20; ++k) {
    const double s = k % 2 ? 0.05 : -0.05;
    m.addStep(stepNumber(static_cast<uint32_t>(k), k == 20 ? EpisodeOutcome::kTimeout : EpisodeOutcome::kNone),
              at(start, Eigen::Vector3d(s, -s, 0.0)));
  }
  EXPECT_EQ(m.summary().smoothness_per_m, 0.0);
  EXPECT_TRUE(std::isnan(m.summary().pathEfficiency()));
  EXPECT_EQ(m.summary().outcome, EpisodeOutcome::kTimeout);
  // Eq. 19 directly: a quarter turn of the velocity at 1 m/s in one step.
  EXPECT_NEAR(EpisodeMetrics::curvature_per_m(Eigen::Vector2d(0, 1), Eigen::Vector2d(-1, 1) / kPeriod_s), 20.0, 1e-12);
}

TEST(EpisodeMetrics, SumsOfASimulatedEpisodeEqualItsSteps) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(5.0, 1.2, 1.5));
  ep.goal_m = Eigen::Vector3d(9.0, 1.2, 1.5);
  Simulator sim(SimConfig{});
  const EpisodeStart start = sim.reset(ep, 48);
  EpisodeMetrics m;
  m.begin(start, sim.state(), 1.0 / sim.config().control_rate_hz);
  RewardTerms sum;
  int events = 0;
  double path = 0.0;
  Eigen::Vector3d prev = sim.state().position_m;
  StepInfo last;
  for (int k = 0; k < 200 && !last.done(); ++k) {
    // Drift into the +y wall first (a collision event), then straight for the goal (yaw 0:
    // base_stabilized is the world frame).
    const Eigen::Vector3d to_goal = (ep.goal_m - sim.state().position_m).normalized();
    sim.setSetpoint(k < 15 ? Setpoint{0.3, 0.8, 0.0, 0.0} : Setpoint{to_goal.x(), to_goal.y(), to_goal.z(), 0.0});
    last = sim.step();
    m.addStep(last, sim.state());
    sum.goal += last.reward.goal;
    sum.collision += last.reward.collision;
    sum.stability += last.reward.stability;
    sum.smoothness += last.reward.smoothness;
    sum.progress += last.reward.progress;
    events += last.collided;
    path += (sim.state().position_m - prev).norm();
    prev = sim.state().position_m;
  }
  const EpisodeSummary& s = m.summary();
  ASSERT_EQ(s.outcome, EpisodeOutcome::kReachedGoal);
  EXPECT_GE(s.collisions, 1);
  EXPECT_EQ(s.collisions, events);
  EXPECT_EQ(s.reward.total(), sum.total());
  EXPECT_EQ(s.reward.collision, sum.collision);
  EXPECT_EQ(s.reward.progress, sum.progress);
  EXPECT_EQ(s.steps, last.step);
  EXPECT_EQ(s.path_length_m, path);
  EXPECT_EQ(s.end_m, sim.state().position_m);
  EXPECT_GT(s.smoothness_per_m, 0.0);  // it turned away from the wall
  EXPECT_GT(s.pathEfficiency(), 0.5);
  EXPECT_LT(s.pathEfficiency(), 1.0);
}

}  // namespace
}  // namespace uav_sim

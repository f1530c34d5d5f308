// Contacts: detection against walls (none in free flight), collision events, crash by a 0.5 s
// press, by the floor (a crash, not a collision event), by tilt, and a head-on impact that
// leaves the state finite.
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace uav_sim {
namespace {

TEST(Contact, FreeFlightHasNoContact) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 31);
  for (int k = 0; k < 60; ++k) {
    sim.setSetpoint(Setpoint{2.0, 0.3 * std::sin(0.2 * k), 0.0, 0.0});
    const StepInfo& info = sim.step();
    ASSERT_FALSE(info.in_contact) << "step " << k;
    ASSERT_FALSE(info.collided);
    ASSERT_EQ(info.reward.collision, 0.0);
  }
}

TEST(Contact, DriftingIntoAWallIsDetectedAsOneCollisionEvent) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(5.0, 1.5, 1.5)), 32);  // sphere surface 0.2 m from the wall
  int first_contact = -1, events = 0;
  for (int k = 0; k < 40 && first_contact < 0; ++k) {
    sim.setSetpoint(Setpoint{0.0, 0.5, 0.0, 0.0});
    const StepInfo& info = sim.step();
    events += info.collided;
    if (info.in_contact) {
      first_contact = k;
      EXPECT_TRUE(info.collided);
      EXPECT_EQ(info.reward.collision, sim.config().reward.collision_penalty);
    }
  }
  ASSERT_GE(first_contact, 0);
  EXPECT_EQ(events, 1);
  EXPECT_GT(sim.state().position_m.y(), 2.0 - 0.3 - 0.05);  // touching: centre ~ radius from the wall
}

TEST(Contact, GrazeCountsOneEventAndDoesNotEndTheEpisode) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(5.0, 1.5, 1.5)), 33);
  int events = 0, contact_steps = 0;
  bool touched = false;
  for (int k = 0; k < 80; ++k) {
    // Towards the wall until touching, then away.
    sim.setSetpoint(Setpoint{0.5, touched ? -0.8 : 0.4, 0.0, 0.0});
    const StepInfo& info = sim.step();
    ASSERT_FALSE(info.done()) << "step " << k;
    events += info.collided;
    contact_steps += info.in_contact;
    touched = touched || info.in_contact;
  }
  EXPECT_TRUE(touched);
  EXPECT_EQ(events, 1);
  EXPECT_LT(contact_steps, 10);  // shorter than the 0.5 s crash rule
  EXPECT_LT(sim.state().position_m.y(), 1.4);  // and it left the wall
}

TEST(Contact, PressingAgainstAWallForHalfASecondCrashes) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(5.0, 1.5, 1.5)), 34);
  int events = 0, contact_steps = 0, steps = 0;
  StepInfo last;
  for (; steps < 100; ++steps) {
    sim.setSetpoint(Setpoint{0.0, 1.0, 0.0, 0.0});
    last = sim.step();
    events += last.collided;
    contact_steps += last.in_contact;
    if (last.done()) break;
  }
  ASSERT_TRUE(last.terminated);
  EXPECT_TRUE(last.crashed);
  EXPECT_EQ(last.outcome, EpisodeOutcome::kCrashedPress);
  EXPECT_FALSE(last.reached_goal);
  EXPECT_EQ(events, 1);
  EXPECT_EQ(contact_steps, 10);  // 0.5 s of contact = 10 control steps in a row
  EXPECT_EQ(last.reward.goal, sim.config().reward.crash_penalty);
  EXPECT_THROW(sim.step(), std::logic_error);
}

TEST(Contact, TouchingTheFloorIsACrashChargedOnceAndNoCollisionEvent) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 35);
  StepInfo last;
  int events = 0, contact_steps = 0;
  double collision_sum = 0.0, goal_sum = 0.0;
  for (int k = 0; k < 100 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{0.0, 0.0, -1.0, 0.0});
    last = sim.step();
    events += last.collided;
    contact_steps += last.in_contact;
    collision_sum += last.reward.collision;
    goal_sum += last.reward.goal;
  }
  EXPECT_TRUE(last.crashed);
  EXPECT_TRUE(last.terminated);
  EXPECT_EQ(last.outcome, EpisodeOutcome::kCrashedFloor);
  EXPECT_STREQ(outcomeName(last.outcome), "crashed_floor");
  // DESIGN 4.4 v3: -200 once (the crash), not -200 collision + -200 crash as in v1.
  EXPECT_EQ(events, 0);
  EXPECT_EQ(contact_steps, 0);
  EXPECT_EQ(collision_sum, 0.0);
  EXPECT_EQ(goal_sum, sim.config().reward.crash_penalty);
  EXPECT_EQ(last.reward.collision, 0.0);
  EXPECT_EQ(last.reward.goal, -200.0);
  EXPECT_LT(sim.state().position_m.z(), 0.35);
}

TEST(Contact, TiltingOverSixtyDegreesIsATiltCrash) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(10.0, 0.0, 2.5)), 37);
  VehicleState s = sim.state();
  s.orientation = rpy(65.0 * M_PI / 180.0, 0.0, 0.0);
  sim.placeVehicle(s);
  sim.setSetpoint(Setpoint{});
  const StepInfo& info = sim.step();
  EXPECT_TRUE(info.crashed);
  EXPECT_EQ(info.outcome, EpisodeOutcome::kCrashedTilt);
  EXPECT_FALSE(info.collided);
  EXPECT_EQ(info.reward.goal, sim.config().reward.crash_penalty);
}

TEST(Contact, HeadOnImpactAtFullSpeedKeepsTheStateFiniteAndOutsideTheObstacle) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(1.5, 0.0, 1.5));
  ep.layout.obstacles = {box(6.0, 0.0, 0.5, 1.0)};  // face at x = 5.5
  Simulator sim(SimConfig{});
  sim.reset(ep, 36);
  StepInfo last;
  double max_x = 0.0;
  for (int k = 0; k < 200 && !last.done(); ++k) {
    sim.setSetpoint(Setpoint{3.0, 0.0, 0.0, 0.0});
    last = sim.step();
    const VehicleState s = sim.state();
    ASSERT_TRUE(s.position_m.allFinite() && s.orientation.coeffs().allFinite() &&
                s.linear_velocity_body_mps.allFinite() && s.angular_velocity_body_radps.allFinite());
    max_x = std::max(max_x, s.position_m.x());
  }
  EXPECT_TRUE(last.crashed);
  EXPECT_LT(max_x, 5.5 - 0.3 + 0.05);  // penetration of the soft contact stays a few cm
}

TEST(Contact, AMovingObstacleHittingAHoveringVehicleIsACollisionThatPushesItAtTheMoversSpeed) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5));
  MovingObstacle mover;
  mover.x_m = 10.0;
  mover.y_min_m = -1.3;
  mover.y_max_m = 1.3;
  ep.layout.movers = {mover};
  SimConfig config;
  config.world.moving_obstacle_speed_mps = 1.0;
  Simulator sim(config);
  // The first episode seed whose mover starts well below the vehicle and moving up.
  uint64_t seed = 0;
  for (;; ++seed) {
    ASSERT_LT(seed, 200u);
    sim.reset(ep, seed);
    const double y0 = sim.moverPositions_m()[0].y();
    sim.step();
    if (y0 < -0.8 && sim.moverPositions_m()[0].y() > y0) break;
  }
  sim.reset(ep, seed);
  int first_contact = -1, events = 0;
  double max_penetration = 0.0, pushed_speed = 0.0;
  for (int k = 0; k < 60; ++k) {
    sim.setSetpoint(Setpoint{});
    const StepInfo& info = sim.step();
    ASSERT_FALSE(info.done());
    events += info.collided;
    const Eigen::Vector2d gap = sim.state().position_m.head<2>() - sim.moverPositions_m()[0];
    max_penetration = std::max(max_penetration, 0.6 - gap.norm());
    if (info.in_contact && first_contact < 0) first_contact = k;
    if (first_contact >= 0 && k == first_contact + 4) {
      pushed_speed = worldVelocity(sim.state()).y();
      break;
    }
  }
  ASSERT_GT(first_contact, 0);
  EXPECT_GE(events, 1);
  EXPECT_LT(max_penetration, 0.005);      // the mover's velocity is in the contact, not only ERP
  EXPECT_NEAR(pushed_speed, 1.0, 0.15);   // the vehicle is carried along at the mover's speed
}

TEST(Contact, ClearanceCostFollowsTheNearestReturnUpToTheContact) {
  SimConfig config;
  config.reward.clearance_cost = 3.0;
  config.reward.clearance_m = 1.5;
  Simulator sim(config);
  sim.reset(emptyCorridor(Eigen::Vector3d(5.0, 0.0, 1.5)), 34);
  double max_cost = 0.0;
  for (int k = 0; k < 80; ++k) {
    sim.setSetpoint(Setpoint{0.0, 0.5, 0.0, 0.0});  // drift towards the wall at y = 2 m
    const StepInfo& info = sim.step();
    if (info.in_contact) break;
    // The nearest return is the wall, 2 - y away (the ring tilts by a few degrees at most).
    const double expected = 3.0 * std::max(0.0, 1.5 - (2.0 - sim.state().position_m.y()));
    ASSERT_NEAR(-info.reward.collision, expected, 0.02) << "step " << k;
    max_cost = std::max(max_cost, expected);
  }
  EXPECT_GT(max_cost, 3.0 * (1.5 - 0.4));  // it got within 0.4 m of the wall, so the cost was exercised

  config.reward.clearance_cost = -1.0;
  EXPECT_THROW(Simulator bad(config), std::invalid_argument);
  config.reward.clearance_cost = 1.0;
  config.reward.clearance_m = 0.0;
  EXPECT_THROW(Simulator bad(config), std::invalid_argument);
}

}  // namespace
}  // namespace uav_sim

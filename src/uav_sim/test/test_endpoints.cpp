// Episode endpoints: the task's draws, the goal jitter and the random starts (WorldParams).
#include "uav_sim/endpoints.hpp"
#include "uav_sim/simulator.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace uav_sim {
namespace {

SimConfig withWorld(double jitter_x, double jitter_z, double random_start) {
  SimConfig c;
  c.world.goal_jitter_x_m = jitter_x;
  c.world.goal_jitter_z_m = jitter_z;
  c.world.random_start_fraction = random_start;
  return c;
}

TEST(Endpoints, GoalJitterMovesTheGoalInXAndZOnlyAndKeepsTheTaskDrawsOfY) {
  Simulator task(SimConfig{}), jittered(withWorld(1.0, 0.5, 0.0));
  double x_lo = 1e9, x_hi = -1e9, z_lo = 1e9, z_hi = -1e9;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    const EpisodeStart a = task.reset(1, seed), b = jittered.reset(1, seed);
    EXPECT_EQ(a.start_m, b.start_m);
    EXPECT_EQ(a.goal_m.y(), b.goal_m.y());
    EXPECT_GE(b.goal_m.x(), 27.5);
    EXPECT_LE(b.goal_m.x(), 29.5);
    EXPECT_GE(b.goal_m.z(), 1.0);
    EXPECT_LE(b.goal_m.z(), 2.0);
    x_lo = std::min(x_lo, b.goal_m.x()), x_hi = std::max(x_hi, b.goal_m.x());
    z_lo = std::min(z_lo, b.goal_m.z()), z_hi = std::max(z_hi, b.goal_m.z());
    EXPECT_EQ(b.goal_m, jittered.reset(1, seed).goal_m);  // deterministic per seed
  }
  EXPECT_LT(x_lo, 27.7);  // the whole range is used
  EXPECT_GT(x_hi, 29.3);
  EXPECT_LT(z_lo, 1.1);
  EXPECT_GT(z_hi, 1.9);
}

TEST(Endpoints, RandomStartsAreClearOfObstaclesAndBeforeTheGoal) {
  const SimConfig c = withWorld(0.0, 0.0, 1.0);
  Simulator sim(c);
  int moved = 0;
  for (uint64_t seed = 1; seed <= 200; ++seed) {
    for (int layout = 0; layout < 6; ++layout) {
      const EpisodeStart e = sim.reset(layout, seed);
      EXPECT_GE(e.start_m.x(), c.world.start_x_m);
      EXPECT_LE(e.start_m.x(), e.goal_m.x() - kRandomStartGoalGap_m);
      EXPECT_LE(std::abs(e.start_m.y()), kEndpointJitterY_m);
      EXPECT_EQ(e.start_m.z(), c.world.start_altitude_m);
      for (const Obstacle& o : sim.layout().obstacles) {
        EXPECT_GE(o.signedDistance_m(e.start_m.head<2>()), c.vehicle.collision_radius_m + kRandomStartClearance_m);
      }
      moved += e.start_m.x() > c.world.start_x_m + 1.0 ? 1 : 0;
    }
  }
  EXPECT_GT(moved, 1000);  // of 1200: most starts are away from the task's start
}

TEST(Endpoints, RandomStartFractionSetsTheShareOfRandomStarts) {
  Simulator sim(withWorld(0.0, 0.0, 0.25));
  int random = 0;
  for (uint64_t seed = 1; seed <= 800; ++seed) random += sim.reset(0, seed).start_m.x() != 1.5 ? 1 : 0;
  EXPECT_GT(random, 150);
  EXPECT_LT(random, 250);
}

TEST(Endpoints, OptionsOutsideTheirRangesAreRefused) {
  EXPECT_THROW(Simulator(withWorld(1.2, 0.0, 0.0)), std::invalid_argument);  // past the clear zone
  EXPECT_THROW(Simulator(withWorld(-0.1, 0.0, 0.0)), std::invalid_argument);
  EXPECT_THROW(Simulator(withWorld(0.0, 1.1, 0.0)), std::invalid_argument);  // 0.4 m above the floor
  EXPECT_THROW(Simulator(withWorld(0.0, 0.0, 1.5)), std::invalid_argument);
  EXPECT_THROW(Simulator(withWorld(0.0, 0.0, -0.1)), std::invalid_argument);
  SimConfig short_corridor = withWorld(1.0, 0.0, 0.0);
  short_corridor.world.goal_x_m = 29.2;
  EXPECT_THROW(Simulator{short_corridor}, std::invalid_argument);  // goal could lie past the end
  EXPECT_NO_THROW(Simulator(withWorld(1.0, 1.0, 1.0)));
}

}  // namespace
}  // namespace uav_sim

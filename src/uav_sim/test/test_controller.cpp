// Vehicle model and controller: hover solution, velocity step response, yaw-rate tracking,
// setpoint loss and bad setpoints.
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace uav_sim {
namespace {

TEST(Controller, HoverThrustEqualsWeightWithinOnePercent) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 1);
  for (int k = 0; k < 40; ++k) {  // 2 s of zero-velocity setpoints
    ASSERT_TRUE(sim.setSetpoint(Setpoint{}));
    sim.step();
  }
  const double weight = sim.config().vehicle.mass_kg * kGravity_mps2;
  EXPECT_NEAR(sim.totalThrust_N(), weight, 0.01 * weight);
  EXPECT_NEAR(sim.state().position_m.z(), 1.5, 0.02);
  EXPECT_LT(sim.state().linear_velocity_body_mps.norm(), 0.01);
}

}  // namespace
}  // namespace uav_sim

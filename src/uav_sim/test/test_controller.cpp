// Vehicle model and controller: hover solution, velocity step response, yaw-rate tracking,
// setpoint limits, setpoint loss and bad setpoints.
#include "test_util.hpp"

#include "uav_sim/controller.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace uav_sim {
namespace {

TEST(Controller, HoverThrustEqualsWeightWithinOnePercent) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 1);
  const double weight = sim.config().vehicle.mass_kg * kGravity_mps2;
  EXPECT_NEAR(sim.totalThrust_N(), weight, 0.01 * weight);  // the hover solution at reset
  fly(sim, Setpoint{}, 40);                                   // and after 2 s of holding still
  EXPECT_NEAR(sim.totalThrust_N(), weight, 0.01 * weight);
  EXPECT_NEAR(sim.state().position_m.z(), 1.5, 0.02);
  EXPECT_LT(sim.state().linear_velocity_body_mps.norm(), 0.01);
}

TEST(Controller, ForwardStepReaches90PercentWithin1p5sWithSmallOvershootAndNoCrossAxisDrift) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 2);
  double t90 = -1.0, peak = 0.0, max_cross_v = 0.0, max_cross_p = 0.0;
  for (int k = 1; k <= 100; ++k) {  // 5 s
    ASSERT_TRUE(sim.setSetpoint(Setpoint{1.0, 0.0, 0.0, 0.0}));
    ASSERT_FALSE(sim.step().done());
    const VehicleState s = sim.state();
    const Eigen::Vector3d v = worldVelocity(s);
    if (t90 < 0.0 && v.x() >= 0.9) t90 = 0.05 * k;
    peak = std::max(peak, v.x());
    max_cross_v = std::max({max_cross_v, std::abs(v.y()), std::abs(v.z())});
    max_cross_p = std::max({max_cross_p, std::abs(s.position_m.y()), std::abs(s.position_m.z() - 1.5)});
  }
  EXPECT_GT(t90, 0.0);
  EXPECT_LE(t90, 1.5);
  EXPECT_LT(peak, 1.2);
  EXPECT_LT(max_cross_v, 0.05);
  EXPECT_LT(max_cross_p, 0.05);
  EXPECT_NEAR(worldVelocity(sim.state()).x(), 1.0, 0.05);
}

TEST(Controller, YawRateTracksCommandWithoutTranslating) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5)), 3);
  fly(sim, Setpoint{0.0, 0.0, 0.0, 0.5}, 40);  // 2 s to settle
  double sum = 0.0;
  for (int k = 0; k < 40; ++k) {
    fly(sim, Setpoint{0.0, 0.0, 0.0, 0.5}, 1);
    sum += (sim.state().orientation * sim.state().angular_velocity_body_radps).z();
  }
  EXPECT_NEAR(sum / 40.0, 0.5, 0.025);
  EXPECT_LT((sim.state().position_m - Eigen::Vector3d(10.0, 0.0, 1.5)).norm(), 0.1);
}

TEST(Controller, SetpointsBeyondActionLimitsAreClippedNotRejected) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 4);
  ASSERT_TRUE(sim.setSetpoint(Setpoint{50.0, 0.0, 0.0, 0.0}));  // large but not absurd
  double peak = 0.0;
  for (int k = 0; k < 80; ++k) {
    sim.setSetpoint(Setpoint{50.0, 0.0, 0.0, 0.0});
    ASSERT_FALSE(sim.step().done());
    peak = std::max(peak, worldVelocity(sim.state()).x());
  }
  EXPECT_EQ(sim.rejectedSetpoints(), 0u);
  EXPECT_GT(peak, 2.7);
  EXPECT_LT(peak, 3.0 * 1.1);  // action limit vx 3 m/s
}

TEST(Controller, SetpointLossForHalfSecondHoldsPosition) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 5);
  fly(sim, Setpoint{1.0, 0.0, 0.0, 0.0}, 30);  // cruising at ~1 m/s
  EXPECT_FALSE(sim.holdingPosition());
  // Silence: no setSetpoint() from here on.
  for (int k = 0; k < 9; ++k) sim.step();  // 0.45 s
  EXPECT_FALSE(sim.holdingPosition());
  Eigen::Vector3d hold_start = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3 && !sim.holdingPosition(); ++k) {
    hold_start = sim.state().position_m;
    sim.step();
  }
  ASSERT_TRUE(sim.holdingPosition());
  for (int k = 0; k < 120; ++k) ASSERT_FALSE(sim.step().done());  // 6 s of silence
  EXPECT_TRUE(sim.holdingPosition());
  EXPECT_LT(worldVelocity(sim.state()).norm(), 0.05);
  EXPECT_LT((sim.state().position_m - hold_start).norm(), 0.1);
  // A valid setpoint ends the hold.
  EXPECT_TRUE(sim.setSetpoint(Setpoint{}));
  EXPECT_FALSE(sim.holdingPosition());
}

TEST(Controller, NanInfAndAbsurdSetpointsAreRejectedCountedAndLeaveTheVehicleUnaffected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Simulator clean(SimConfig{}), dirty(SimConfig{});
  clean.reset(emptyCorridor(), 6);
  dirty.reset(emptyCorridor(), 6);
  const Setpoint good{0.8, 0.2, 0.1, 0.3};
  uint64_t expected_rejections = 0;
  for (int k = 0; k < 40; ++k) {
    ASSERT_TRUE(clean.setSetpoint(good));
    ASSERT_TRUE(dirty.setSetpoint(good));
    for (const double bad : {nan, inf, -inf, 1e3, -1e6}) {
      for (int c = 0; c < 4; ++c) {
        Setpoint sp = good;
        double* fields[4] = {&sp.vx_mps, &sp.vy_mps, &sp.vz_mps, &sp.yaw_rate_radps};
        *fields[c] = bad;
        EXPECT_FALSE(dirty.setSetpoint(sp));
        ++expected_rejections;
      }
    }
    clean.step();
    dirty.step();
  }
  EXPECT_EQ(dirty.rejectedSetpoints(), expected_rejections);
  EXPECT_EQ(clean.rejectedSetpoints(), 0u);
  const VehicleState a = clean.state(), b = dirty.state();
  EXPECT_EQ(0, std::memcmp(a.position_m.data(), b.position_m.data(), sizeof(double) * 3));
  EXPECT_EQ(0, std::memcmp(a.linear_velocity_body_mps.data(), b.linear_velocity_body_mps.data(), sizeof(double) * 3));
  EXPECT_TRUE(b.position_m.allFinite());
}

TEST(Controller, RejectedSetpointsDoNotRefreshTheTimeout) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(), 7);
  const Setpoint bad{std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0, 0.0};
  for (int k = 0; k < 12; ++k) {  // 0.6 s of only bad setpoints
    EXPECT_FALSE(sim.setSetpoint(bad));
    sim.step();
  }
  EXPECT_TRUE(sim.holdingPosition());
}

}  // namespace
}  // namespace uav_sim

namespace uav_sim {
namespace {

ControlInput hoverInput(const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity()) {
  return ControlInput{Eigen::Vector3d(0.0, 0.0, 1.5), Eigen::Vector3d::Zero(), rotation, Eigen::Vector3d::Zero()};
}

TEST(ControllerUnit, ThrustTiltIsLimitedTo45DegreesWithVerticalPriority) {
  const SimConfig config;
  Controller controller(config.controller, config.vehicle);
  controller.reset(0.0);
  ControlTarget target;
  target.velocity_world_mps = Eigen::Vector3d(12.0, 5.0, 0.0);  // a huge error: saturates the tilt
  controller.update(target, hoverInput(), 1.0 / 400.0);
  const Eigen::Vector3d a = controller.accelerationSetpoint_mps2();
  const double tilt = std::atan2(a.head<2>().norm(), a.z() + kGravity_mps2);
  EXPECT_NEAR(tilt, M_PI / 4, 1e-9);
  EXPECT_NEAR(a.z(), 0.0, 1e-9);  // level flight kept: vertical first
  EXPECT_NEAR(a.y() / a.x(), 5.0 / 12.0, 1e-9);  // direction of the error kept
}

TEST(ControllerUnit, BodyRateSetpointsStayWithinPx4Limits) {
  const SimConfig config;
  Controller controller(config.controller, config.vehicle);
  controller.reset(0.0);
  const Eigen::Matrix3d rolled = rpy(M_PI / 2, 0.0, 0.0).toRotationMatrix();  // 90 deg off level
  controller.update(ControlTarget{}, hoverInput(rolled), 1.0 / 400.0);
  const Eigen::Vector3d w = controller.rateSetpoint_radps();
  EXPECT_NEAR(w.x(), -config.controller.gains.rate_roll_pitch_max_radps, 1e-12);  // rolls back, saturated
  EXPECT_LE(std::abs(w.y()), config.controller.gains.rate_roll_pitch_max_radps);
  EXPECT_LE(std::abs(w.z()), config.controller.gains.rate_yaw_max_radps);
}

TEST(ControllerUnit, RotorAllocationRoundTripsAndFollowsTheXFrame) {
  const VehicleParams vehicle;
  const RotorAllocation allocation(vehicle);
  const Eigen::Vector4d wrench(15.0, 0.2, -0.1, 0.05);
  EXPECT_LT((allocation.wrench(allocation.rotorThrusts_N(wrench)) - wrench).norm(), 1e-12);
  const Eigen::Vector4d hover = allocation.rotorThrusts_N(Eigen::Vector4d(16.0, 0.0, 0.0, 0.0));
  EXPECT_LT((hover - Eigen::Vector4d::Constant(4.0)).norm(), 1e-12);
  // +roll torque (about +x, left side up): the left rotors (1 rear-left, 2 front-left) push more.
  const Eigen::Vector4d roll = allocation.rotorThrusts_N(Eigen::Vector4d(16.0, 0.1, 0.0, 0.0)) - hover;
  EXPECT_GT(roll[1], 0.0);
  EXPECT_GT(roll[2], 0.0);
  EXPECT_LT(roll[0], 0.0);
  EXPECT_LT(roll[3], 0.0);
  // +pitch torque (nose down in FLU): the rear rotors (1, 3) push more.
  const Eigen::Vector4d pitch = allocation.rotorThrusts_N(Eigen::Vector4d(16.0, 0.0, 0.1, 0.0)) - hover;
  EXPECT_GT(pitch[1], 0.0);
  EXPECT_GT(pitch[3], 0.0);
  EXPECT_LT(pitch[0], 0.0);
  EXPECT_LT(pitch[2], 0.0);
  // +yaw torque: the +z-reaction rotors (0, 1) push more.
  const Eigen::Vector4d yaw = allocation.rotorThrusts_N(Eigen::Vector4d(16.0, 0.0, 0.0, 0.01)) - hover;
  EXPECT_GT(yaw[0], 0.0);
  EXPECT_GT(yaw[1], 0.0);
  EXPECT_LT(yaw[2], 0.0);
  EXPECT_LT(yaw[3], 0.0);
}

}  // namespace
}  // namespace uav_sim

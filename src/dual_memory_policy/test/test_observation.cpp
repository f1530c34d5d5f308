// The 371-float observation (v3 and v4) from known geometry: scan handling and resampling, each
// version's lidar encoding, the base_stabilized velocity and goal, the gravity vector of a
// yawed/tilted vehicle, altitude.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "dual_memory_policy/observation.hpp"

namespace dmp = dual_memory_policy;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kDeg = M_PI / 180.0;
const std::array<float, dmp::kActDim> kLimits{3.0f, 1.0f, 1.0f, 1.0f};

dmp::ScanView standardScan(const std::vector<float>& ranges) {
  dmp::ScanView scan;
  scan.ranges_m = ranges.data();
  scan.count = static_cast<int>(ranges.size());
  return scan;
}

dmp::Quaternion ypr(double yaw, double pitch, double roll) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
  return q;  // converts in this translation unit
}

// goal_stab_m: the goal relative to the vehicle in base_stabilized, in metres.
void expectTail(const dmp::Observation& obs, const Eigen::Vector3d& vel, const Eigen::Vector3d& g,
                const Eigen::Vector3d& goal_stab_m, double altitude_m) {
  const Eigen::Vector3d scale(2.0, 2.0, 2.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(obs[360 + i], vel[i], 1e-6) << "velocity " << i;
    EXPECT_NEAR(obs[363 + i], g[i], 1e-6) << "gravity " << i;
    EXPECT_NEAR(obs[366 + i], std::clamp(goal_stab_m[i] / scale[i], -1.0, 1.0), 1e-6) << "goal offset " << i;
  }
  EXPECT_NEAR(obs[369], std::min(goal_stab_m.norm(), 30.0) / 30.0, 1e-6) << "goal distance";
  EXPECT_NEAR(obs[370], altitude_m / 5.0, 1e-6) << "altitude";
}

// Special values read the same in both encodings; beams 6-8 and the rest show each one's scale.
TEST(Observation, test_scan_special_values_and_both_lidar_encodings_of_level_vehicle) {
  const auto v4 = [](double r) { return std::log(std::clamp(r, 0.25, 5.0) / 0.25) / std::log(20.0); };
  std::vector<float> ranges(360, 2.5f);
  ranges[0] = kInf;                                         // no return
  ranges[1] = -kInf;                                        // under range_min (REP-117)
  ranges[2] = std::numeric_limits<float>::quiet_NaN();      // invalid
  ranges[3] = 0.03f;                                        // below range_min 0.06
  ranges[4] = 7.0f;                                         // beyond range_max 5
  ranges[5] = 5.0f;
  ranges[6] = 0.2f;                                         // v4: inside the vehicle's reach, 0
  ranges[7] = 0.3f;                                         // about contact
  ranges[8] = 0.6f;
  ranges[9] = 0.06f;                                        // at range_min, compared in float: a return
  dmp::VehicleView vehicle;
  vehicle.linear_velocity_body_mps = {1.5, -0.5, 0.2};
  for (const int version : {3, 4}) {
    SCOPED_TRACE("observation v" + std::to_string(version));
    const auto expected = [&](double r) { return version == 3 ? r / 5.0 : v4(r); };
    dmp::Observation obs;
    dmp::buildObservation(standardScan(ranges), vehicle, {30.0, 15.0, 3.0}, kLimits, version, obs);
    EXPECT_EQ(obs[0], 1.0f);
    EXPECT_EQ(obs[1], 0.0f);
    EXPECT_EQ(obs[2], 1.0f);
    EXPECT_EQ(obs[3], 0.0f);
    EXPECT_EQ(obs[4], 1.0f);
    EXPECT_FLOAT_EQ(obs[5], 1.0f);
    EXPECT_NEAR(obs[9], version == 3 ? 0.012 : 0.0, 1e-6);
    for (int i = 6; i < 360; ++i) EXPECT_NEAR(obs[i], expected(ranges[i]), 1e-6) << "beam " << i;
    expectTail(obs, {0.5, -0.5, 0.2}, {0, 0, -1}, {30.0, 15.0, 3.0}, 0.0);  // 33.7 m: clipped to 1
  }
  // v4 gives contact and 0.6 m the gap v3 squeezed into 0.06; both are monotonic in range.
  EXPECT_GT(dmp::lidarInput(0.6f, 4) - dmp::lidarInput(0.3f, 4), 0.2f);
  for (float r = 0.25f; r < 5.0f; r += 0.05f) {
    EXPECT_LT(dmp::lidarInput(r, 4), dmp::lidarInput(r + 0.05f, 4)) << r;
    EXPECT_FLOAT_EQ(dmp::lidarInput(r, 3), r / 5.0f) << r;
  }
}

TEST(Observation, test_standard_layout_maps_each_beam_to_its_own_bin) {
  std::vector<float> ranges(360);
  for (int i = 0; i < 360; ++i) ranges[i] = 0.1f + 0.01f * i;
  for (const double angle_min : {-M_PI, static_cast<double>(static_cast<float>(-M_PI))}) {
    dmp::ScanView scan = standardScan(ranges);
    scan.angle_min_rad = angle_min;  // also as a float32 LaserScan carries it
    scan.angle_increment_rad = static_cast<float>(2.0 * M_PI / 360.0);
    std::array<float, 360> bins;
    dmp::resampleScan(scan, bins);
    for (int i = 0; i < 360; ++i) EXPECT_EQ(bins[i], ranges[i]) << "beam " << i;
  }
}

TEST(Observation, test_scan_starting_at_zero_angle_is_rotated_into_bins) {
  std::vector<float> ranges(360);
  for (int i = 0; i < 360; ++i) ranges[i] = 0.1f + 0.01f * i;
  dmp::ScanView scan = standardScan(ranges);
  scan.angle_min_rad = 0.0;  // 0 .. 2pi, as some drivers publish
  std::array<float, 360> bins;
  dmp::resampleScan(scan, bins);
  for (int i = 0; i < 360; ++i) EXPECT_EQ(bins[(i + 180) % 360], ranges[i]) << "beam " << i;
}

TEST(Observation, test_720_beam_scan_takes_minimum_per_bin) {
  // Half-degree beams offset by 0.1 deg: beam j sits at bin round(j/2 + 0.2), so bin k holds
  // beams 2k-1 and 2k (no ties).
  std::vector<float> ranges(720, 4.0f);
  ranges[1] = 3.0f;  // bin 1
  ranges[2] = 2.0f;  // bin 1
  ranges[3] = 1.0f;  // bin 2
  ranges[4] = 4.5f;  // bin 2
  ranges[719] = 0.5f;  // angle 179.6 deg -> bin 360 = bin 0
  dmp::ScanView scan = standardScan(ranges);
  scan.angle_min_rad = -M_PI + 0.1 * kDeg;
  scan.angle_increment_rad = 0.5 * kDeg;
  std::array<float, 360> bins;
  dmp::resampleScan(scan, bins);
  EXPECT_EQ(bins[1], 2.0f);
  EXPECT_EQ(bins[2], 1.0f);
  EXPECT_EQ(bins[0], 0.5f);
  for (int k = 3; k < 360; ++k) EXPECT_EQ(bins[k], 4.0f) << "bin " << k;
}

TEST(Observation, test_270_degree_scan_leaves_rear_bins_without_return) {
  // A 1081-beam, 0.25-degree, -135..135 degree lidar (Hokuyo UTM-30LX layout).
  std::vector<float> ranges(1081, 2.0f);
  ranges[540] = 1.0f;  // straight ahead, 0 deg -> bin 180
  dmp::ScanView scan = standardScan(ranges);
  scan.angle_min_rad = -135.0 * kDeg;
  scan.angle_increment_rad = 0.25 * kDeg;
  scan.range_max_m = 30.0;
  dmp::Observation obs;
  dmp::buildObservation(scan, dmp::VehicleView{}, dmp::Vector3{}, kLimits, 3, obs);
  for (int k = 0; k < 360; ++k) {
    const bool in_view = k >= 45 && k <= 315;
    const float expected = k == 180 ? 0.2f : (in_view ? 0.4f : 1.0f);
    EXPECT_FLOAT_EQ(obs[k], expected) << "bin " << k;
  }
}

TEST(Observation, test_yawed_vehicle_sees_goal_and_velocity_in_base_stabilized) {
  dmp::VehicleView vehicle;
  vehicle.orientation = ypr(90.0 * kDeg, 0.0, 0.0);  // nose along odom +y
  vehicle.position_m = {2.0, 1.0, 1.0};
  vehicle.linear_velocity_body_mps = {1.5, 0.0, 0.0};
  std::vector<float> ranges(360, 2.5f);
  dmp::Observation obs;
  dmp::buildObservation(standardScan(ranges), vehicle, {2.0, 13.0, 1.0}, kLimits, dmp::kObsVersion, obs);
  // Goal 12 m along odom +y is 12 m straight ahead; forward flight stays forward.
  expectTail(obs, {0.5, 0.0, 0.0}, {0, 0, -1}, {12.0, 0.0, 0.0}, 1.0);
}

TEST(Observation, test_pitched_vehicle_reports_gravity_in_body_and_level_velocity) {
  const double pitch = 0.2;  // nose down (FLU, rotation about +y)
  dmp::VehicleView vehicle;
  vehicle.orientation = ypr(0.0, pitch, 0.0);
  vehicle.linear_velocity_body_mps = {1.0, 0.0, 0.0};
  std::vector<float> ranges(360, 2.5f);
  dmp::Observation obs;
  dmp::buildObservation(standardScan(ranges), vehicle, {3.0, 0.0, 0.0}, kLimits, dmp::kObsVersion, obs);
  // Body x points forward and down: in base_stabilized that is (cos, 0, -sin).
  expectTail(obs, {std::cos(pitch) / 3.0, 0.0, -std::sin(pitch)},
             {std::sin(pitch), 0.0, -std::cos(pitch)}, {3.0, 0.0, 0.0}, 0.0);
}

TEST(Observation, test_yawed_and_rolled_vehicle_keeps_goal_frame_yaw_only) {
  const double yaw = 30.0 * kDeg, roll = 20.0 * kDeg;
  dmp::VehicleView vehicle;
  vehicle.orientation = ypr(yaw, 0.0, roll);
  vehicle.position_m = {10.0, -2.0, 1.0};
  vehicle.linear_velocity_body_mps = {0.0, 1.0, 0.0};
  const Eigen::Vector3d goal_in_stab(6.0, 3.0, 1.5);
  const Eigen::Vector3d goal =
      Eigen::Vector3d(10.0, -2.0, 1.0) + Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * goal_in_stab;
  std::vector<float> ranges(360, 2.5f);
  dmp::Observation obs;
  dmp::buildObservation(standardScan(ranges), vehicle, goal, kLimits, dmp::kObsVersion, obs);
  // Roll does not turn the goal vector; body +y (left, rolled) is (0, cos, sin) when level.
  expectTail(obs, {0.0, std::cos(roll), std::sin(roll)}, {0.0, -std::sin(roll), -std::cos(roll)},
             goal_in_stab, 1.0);
}

TEST(Observation, test_goal_offset_is_clipped_per_axis_and_altitude_is_odom_z) {
  dmp::VehicleView vehicle;
  vehicle.orientation = ypr(0.0, 0.1, -0.1);  // roll and pitch do not turn base_stabilized
  vehicle.position_m = {1.5, 0.2, 1.5};
  std::vector<float> ranges(360, 2.5f);
  dmp::Observation obs;
  // 40 m ahead, 3 m left, 0.5 m down: x and y clip, z reads -0.25.
  dmp::buildObservation(standardScan(ranges), vehicle, {41.5, 3.2, 1.0}, kLimits, dmp::kObsVersion, obs);
  EXPECT_EQ(obs[366], 1.0f);
  EXPECT_EQ(obs[367], 1.0f);
  EXPECT_NEAR(obs[368], -0.25, 1e-6);
  EXPECT_NEAR(obs[369], 1.0, 1e-7);  // the distance clips at 30 m
  EXPECT_NEAR(obs[370], 0.3, 1e-7);
  // A 0.5 mm error is a 0.5 mm / 2 m input, not a direction (v2's unit vector had none there).
  dmp::buildObservation(standardScan(ranges), vehicle, {1.5, 0.2, 1.5005}, kLimits, dmp::kObsVersion, obs);
  EXPECT_NEAR(obs[368], 0.0005 / 2.0, 1e-8);
  EXPECT_NEAR(obs[369], 0.0005 / 30.0, 1e-8);
}

TEST(Observation, test_yaw_of_quaternion_ignores_roll_and_pitch) {
  EXPECT_NEAR(dmp::yawOf(ypr(1.0, 0.3, -0.4)), 1.0, 1e-12);
  EXPECT_NEAR(dmp::yawOf(ypr(-2.5, -0.2, 0.5)), -2.5, 1e-12);
}

}  // namespace

// THE builder of the 371-float observation, versions 3 and 4 (docs/design.md, observation); the
// policy node and the rollout worker both call it, from plain values, with the version of the
// weight file they run, so they cannot drift apart. Allocation-free.
//
//   [0, 360)    lidar: 360 one-degree bins centred at -pi + i*2pi/360, each in [0, 1]
//               (no return, NaN or beyond range_max -> 1; -Inf or under range_min -> 0):
//               v4: log(r / 0.25 m) / log(5 m / 0.25 m), clipped: equal steps per ratio of
//                   range, so contact (~0.3 m) and 0.6 m differ by 0.23 (probe AM,
//                   docs/training.md: unseen success up 7-9 points on two seeds);
//               v3: r / 5 m (contact and 0.6 m differ by 0.06)
//   [360, 363)  linear velocity in base_stabilized / per-axis action limits (vx, vy, vz)
//   [363, 366)  unit gravity vector in base_link, R^T (0, 0, -1)
//   [366, 369)  vehicle-to-goal offset in base_stabilized, per axis / 2 m, clipped to [-1, 1]:
//               a sideways or height error reads the same at any distance (v2's unit vector made
//               a 1 m error 25 m away a 0.04 input, and trained policies ignored it), and the
//               last metres ahead are as visible as a sideways error (/ 30 m they were not)
//   369         goal distance min(d, 30 m) / 30 m
//   370         altitude: the odom position's z / 5 m (the sim's odom origin is on the floor; a
//               real vehicle's is its take-off point). A 2-D lidar sees neither floor nor roof.
#pragma once

#include <array>
#include <cmath>
#include <utility>

#include "dual_memory_policy/model_config.hpp"

namespace dual_memory_policy {

constexpr int kLidarBins = 360;
constexpr double kLidarScaleM = 5.0;
constexpr double kLidarNearM = 0.25;  // v4: ranges at or under this read 0
constexpr double kGoalScaleM = 30.0;
constexpr double kAltitudeScaleM = 5.0;
// Per-axis scale of the goal offset (the distance input tells how far beyond it the goal is).
constexpr std::array<double, 3> kGoalOffsetScaleM = {2.0, 2.0, 2.0};

using Observation = std::array<float, kObsDim>;

// A scan as sensor_msgs/LaserScan describes it (any beam count, any field of view).
struct ScanView {
  const float* ranges_m = nullptr;
  int count = 0;
  double angle_min_rad = -M_PI;
  double angle_increment_rad = 2.0 * M_PI / kLidarBins;
  double range_min_m = 0.06;
  double range_max_m = 5.0;
};

// Plain structs, not Eigen fixed-size types: the core is built with AVX2, where an
// Eigen::Quaterniond is 32-byte aligned, and its callers need not be; plain doubles have one
// layout everywhere.
// The templated constructors take an Eigen::Quaterniond / Eigen::Vector3d (or anything with
// w(), x(), ...) and run inline in the caller, i.e. with the caller's own layout of that type.
struct Quaternion {  // Hamilton, (w, x, y, z); need not be normalised
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
  Quaternion() = default;
  Quaternion(double w_in, double x_in, double y_in, double z_in)
      : w(w_in), x(x_in), y(y_in), z(z_in) {}
  template <typename Q, typename = decltype(std::declval<const Q&>().w())>
  Quaternion(const Q& q) : w(q.w()), x(q.x()), y(q.y()), z(q.z()) {}  // NOLINT: implicit
};
struct Vector3 {
  double x = 0.0, y = 0.0, z = 0.0;
  Vector3() = default;
  Vector3(double x_in, double y_in, double z_in) : x(x_in), y(y_in), z(z_in) {}
  template <typename V, typename = decltype(std::declval<const V&>().z())>
  Vector3(const V& v) : x(v.x()), y(v.y()), z(v.z()) {}  // NOLINT: implicit
};

struct VehicleView {
  Quaternion orientation;            // base_link in odom
  Vector3 linear_velocity_body_mps;  // in base_link
  Vector3 position_m;                // in odom
};

// Resamples a scan into the 360 bins by beam angle (nearest bin, minimum range per bin; empty
// bins = +Inf). Each beam is first classified: NaN, +Inf or > range_max -> +Inf (no return),
// -Inf or < range_min -> -Inf (too close), else its range. The 360-beam layout maps 1:1.
void resampleScan(const ScanView& scan, std::array<float, kLidarBins>& bins_m) noexcept;

// Heading of base_link's x axis in odom: base_stabilized is odom rotated by this yaw.
double yawOf(const Quaternion& orientation) noexcept;

// The lidar bin's input for a resampled range (+-Inf allowed) under obs_version (3 or 4; any
// other is read as kObsVersion: the weight file loader has refused it already).
float lidarInput(float range_m, int obs_version) noexcept;

void buildObservation(const ScanView& scan, const VehicleView& vehicle, const Vector3& goal_odom_m,
                      const std::array<float, kActDim>& action_limits, int obs_version,
                      Observation& obs) noexcept;

}  // namespace dual_memory_policy

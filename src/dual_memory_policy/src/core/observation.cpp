#include "dual_memory_policy/observation.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dual_memory_policy {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

Eigen::Quaterniond toEigen(const Quaternion& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized(); }
Eigen::Vector3d toEigen(const Vector3& v) { return Eigen::Vector3d(v.x, v.y, v.z); }

// Compared in float: LaserScan carries range_min/max as float32, so 0.06f is not "under" 0.06.
float classifyBeam(float r, float range_min_m, float range_max_m) noexcept {
  if (std::isnan(r) || r > range_max_m) return kInf;  // +Inf included
  if (r < range_min_m) return -kInf;                  // -Inf included
  return r;
}

}  // namespace

void resampleScan(const ScanView& scan, std::array<float, kLidarBins>& bins_m) noexcept {
  bins_m.fill(kInf);
  const double bin_width = 2.0 * M_PI / kLidarBins;
  for (int i = 0; i < scan.count; ++i) {
    const double angle = scan.angle_min_rad + i * scan.angle_increment_rad;
    // Bin centres are -pi + k * width, so (angle + pi) / width rounds to k (mod 360).
    const double k = std::nearbyint((angle + M_PI) / bin_width);
    int bin = static_cast<int>(std::fmod(k, static_cast<double>(kLidarBins)));
    if (bin < 0) bin += kLidarBins;
    const float r = classifyBeam(scan.ranges_m[i], static_cast<float>(scan.range_min_m),
                                 static_cast<float>(scan.range_max_m));
    bins_m[bin] = std::min(bins_m[bin], r);
  }
}

double yawOf(const Quaternion& orientation) noexcept {
  const Eigen::Matrix3d r = toEigen(orientation).toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

float lidarInput(float range_m, int obs_version) noexcept {
  // Clamping first maps +Inf to 1 and -Inf to 0 in both forms.
  if (obs_version == 3) return static_cast<float>(std::clamp(range_m / kLidarScaleM, 0.0, 1.0));
  const double r = std::clamp(static_cast<double>(range_m), kLidarNearM, kLidarScaleM);
  return static_cast<float>(std::log(r / kLidarNearM) / std::log(kLidarScaleM / kLidarNearM));
}

void buildObservation(const ScanView& scan, const VehicleView& vehicle, const Vector3& goal_odom_m,
                      const std::array<float, kActDim>& action_limits, int obs_version,
                      Observation& obs) noexcept {
  std::array<float, kLidarBins> bins;
  resampleScan(scan, bins);
  for (int i = 0; i < kLidarBins; ++i) obs[i] = lidarInput(bins[i], obs_version);

  const Eigen::Matrix3d world_from_body = toEigen(vehicle.orientation).toRotationMatrix();
  const double yaw = std::atan2(world_from_body(1, 0), world_from_body(0, 0));
  const Eigen::Matrix3d stab_from_world =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix().transpose();

  const Eigen::Vector3d v_stab =
      stab_from_world * (world_from_body * toEigen(vehicle.linear_velocity_body_mps));
  const Eigen::Vector3d gravity_body = world_from_body.transpose() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d goal_stab =
      stab_from_world * (toEigen(goal_odom_m) - toEigen(vehicle.position_m));
  const double goal_distance = goal_stab.norm();
  for (int i = 0; i < 3; ++i) {
    obs[kLidarBins + i] = static_cast<float>(v_stab[i] / action_limits[i]);
    obs[kLidarBins + 3 + i] = static_cast<float>(gravity_body[i]);
    obs[kLidarBins + 6 + i] = static_cast<float>(std::clamp(goal_stab[i] / kGoalOffsetScaleM[i], -1.0, 1.0));
  }
  obs[kLidarBins + 9] = static_cast<float>(std::min(goal_distance, kGoalScaleM) / kGoalScaleM);
  obs[kLidarBins + 10] = static_cast<float>(vehicle.position_m.z / kAltitudeScaleM);
}

}  // namespace dual_memory_policy

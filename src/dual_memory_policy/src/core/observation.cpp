#include "dual_memory_policy/observation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace dual_memory_policy {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

float classifyBeam(float r, double range_min_m, double range_max_m) noexcept {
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
    const float r = classifyBeam(scan.ranges_m[i], scan.range_min_m, scan.range_max_m);
    bins_m[bin] = std::min(bins_m[bin], r);
  }
}

double yawOf(const Eigen::Quaterniond& orientation) noexcept {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

void buildObservation(const ScanView& scan, const VehicleView& vehicle,
                      const Eigen::Vector3d& goal_odom_m,
                      const std::array<float, kActDim>& action_limits,
                      Observation& obs) noexcept {
  std::array<float, kLidarBins> bins;
  resampleScan(scan, bins);
  for (int i = 0; i < kLidarBins; ++i) {
    // +Inf / kLidarScaleM clips to 1, -Inf to 0.
    obs[i] = static_cast<float>(std::clamp(bins[i] / kLidarScaleM, 0.0, 1.0));
  }

  const Eigen::Quaterniond q = vehicle.orientation.normalized();
  const Eigen::Matrix3d world_from_body = q.toRotationMatrix();
  const Eigen::AngleAxisd yaw(yawOf(q), Eigen::Vector3d::UnitZ());
  const Eigen::Matrix3d stab_from_world = yaw.toRotationMatrix().transpose();

  const Eigen::Vector3d v_stab =
      stab_from_world * (world_from_body * vehicle.linear_velocity_body_mps);
  const Eigen::Vector3d gravity_body = world_from_body.transpose() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d goal_stab = stab_from_world * (goal_odom_m - vehicle.position_m);
  for (int i = 0; i < 3; ++i) {
    obs[kLidarBins + i] = static_cast<float>(v_stab[i] / action_limits[i]);
    obs[kLidarBins + 3 + i] = static_cast<float>(gravity_body[i]);
    obs[kLidarBins + 6 + i] = static_cast<float>(goal_stab[i] / kGoalScaleM);
  }
}

}  // namespace dual_memory_policy

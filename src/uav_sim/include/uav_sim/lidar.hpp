// The 360-beam body-fixed lidar. Two casters over the same ODE geometry: an exact analytic one
// (boxes, cylinders, planes; poses and sizes read from ODE each scan) used by the simulator, and
// one made of ODE ray geoms (dSpaceCollide2) kept as the reference the analytic one is tested
// against. See docs/simulator.md for why the analytic one is used.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/ray_lidar.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>
#include <ode/ode.h>

#include <array>
#include <random>
#include <vector>

namespace uav_sim {

using BeamRanges = std::array<double, kNumBeams>;  // noise-free, +inf where nothing is hit

// One beam's published range: true_range + noise, +inf beyond range_max or no hit (REP-117),
// -inf under range_min.
float finishRange(double true_range_m, double noise_m, const LidarParams& params);

class Lidar {
 public:
  explicit Lidar(const LidarParams& params);
  Lidar(const Lidar&) = delete;
  Lidar& operator=(const Lidar&) = delete;

  // Beam i points along rotation * (cos a_i, sin a_i, 0), a_i = -pi + i * 2pi/360.
  void castAnalytic(dSpaceID world_space, const Eigen::Vector3d& origin_m,
                    const Eigen::Matrix3d& rotation, BeamRanges& out) const;
  void castOdeRays(dSpaceID world_space, const Eigen::Vector3d& origin_m,
                   const Eigen::Matrix3d& rotation, BeamRanges& out);
  // Adds N(0, noise_sd) to every hit, then applies REP-117 (finishRange).
  void finishScan(const BeamRanges& true_ranges, std::mt19937_64& rng, double stamp_s,
                  LidarScan& scan) const;
  // The noise of the scans finished from now on (Simulator: from an episode's start).
  void setNoiseSd(double noise_sd_m) { params_.noise_sd_m = noise_sd_m; }

 private:
  LidarParams params_;
  std::array<double, kNumBeams> cos_{};
  std::array<double, kNumBeams> sin_{};
  RayLidar rays_;                   // the same 360 beams as ODE rays
  std::vector<double> ray_ranges_;  // scratch of castOdeRays
};

}  // namespace uav_sim

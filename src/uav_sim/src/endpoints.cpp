#include "uav_sim/endpoints.hpp"

#include "random.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace uav_sim {

namespace {

constexpr int kRandomStartTries = 64;
constexpr double kAltitudeMargin_m = 0.5;  // from the floor and the roof

bool finiteNonNegative(double x) { return std::isfinite(x) && x >= 0.0; }

bool clearOfStatics(const Layout& layout, const Eigen::Vector2d& p, double clearance_m) {
  return std::all_of(layout.obstacles.begin(), layout.obstacles.end(),
                     [&](const Obstacle& o) { return o.signedDistance_m(p) >= clearance_m; });
}

}  // namespace

void validateEndpointOptions(const WorldParams& w) {
  if (!finiteNonNegative(w.goal_jitter_x_m) || w.goal_jitter_x_m > kClearZone_m - 0.5) {
    throw std::invalid_argument("world.goal_jitter_x_m must be in [0, " + std::to_string(kClearZone_m - 0.5) +
                                "] m: the goal stays in the obstacle-free zone");
  }
  if (w.goal_x_m + w.goal_jitter_x_m >= w.length_m) {
    throw std::invalid_argument("world.goal_x_m + world.goal_jitter_x_m must be inside the corridor");
  }
  if (!finiteNonNegative(w.goal_jitter_z_m) || w.start_altitude_m - w.goal_jitter_z_m < kAltitudeMargin_m ||
      w.start_altitude_m + w.goal_jitter_z_m > w.height_m - kAltitudeMargin_m) {
    throw std::invalid_argument("world.goal_jitter_z_m must be >= 0 and keep the goal 0.5 m from the floor and the roof");
  }
  if (!(w.random_start_fraction >= 0.0 && w.random_start_fraction <= 1.0)) {
    throw std::invalid_argument("world.random_start_fraction must be in [0, 1]");
  }
}

Endpoints drawEndpoints(std::mt19937_64& rng, const Layout& layout, const WorldParams& w, double vehicle_radius_m) {
  Endpoints e;
  const double start_y = uniform(rng, -kEndpointJitterY_m, kEndpointJitterY_m);
  const double goal_y = uniform(rng, -kEndpointJitterY_m, kEndpointJitterY_m);
  e.start_m = {w.start_x_m, start_y, w.start_altitude_m};
  e.goal_m = {w.goal_x_m, goal_y, w.start_altitude_m};
  if (w.goal_jitter_x_m > 0.0) e.goal_m.x() += uniform(rng, -w.goal_jitter_x_m, w.goal_jitter_x_m);
  if (w.goal_jitter_z_m > 0.0) e.goal_m.z() += uniform(rng, -w.goal_jitter_z_m, w.goal_jitter_z_m);
  if (w.random_start_fraction > 0.0 && uniform01(rng) < w.random_start_fraction) {
    // Rejection sampling; a layout too crowded to give a clear point keeps the task's start.
    for (int i = 0; i < kRandomStartTries; ++i) {
      const Eigen::Vector2d p(uniform(rng, w.start_x_m, e.goal_m.x() - kRandomStartGoalGap_m),
                              uniform(rng, -kEndpointJitterY_m, kEndpointJitterY_m));
      if (clearOfStatics(layout, p, vehicle_radius_m + kRandomStartClearance_m)) {
        e.start_m.head<2>() = p;
        break;
      }
    }
  }
  return e;
}

}  // namespace uav_sim

// RayLidar (any beam layout) and Simulator::castScan: a 720-beam, 270-degree lidar sees what the
// simulator's 360-beam analytic lidar sees along the directions both have, and taking its scans
// changes nothing in the episode.
#include "test_util.hpp"

#include "uav_sim/lidar.hpp"
#include "uav_sim/ray_lidar.hpp"
#include "uav_sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

namespace uav_sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
// 720 beams over 270 deg from -135 deg, 0.375 deg apart: every 8th beam is a whole degree.
const BeamLayout kHokuyoLike{720, -135.0 * kDeg, 0.375 * kDeg};

// The analytic 360-beam lidar's index of whole degree `deg` (beam i at -180 + i deg).
int analyticIndex(int deg) { return deg + 180; }

TEST(RayLidar, CentredLayoutSpansTheFieldOfViewWithBothEnds) {
  const BeamLayout l = centredLayout(721, 270.0 * kDeg);
  EXPECT_NEAR(l.angle_min_rad, -135.0 * kDeg, 1e-12);
  EXPECT_NEAR(l.angle_min_rad + 720 * l.angle_increment_rad, 135.0 * kDeg, 1e-12);
  EXPECT_NEAR(l.angle_increment_rad, 0.375 * kDeg, 1e-12);
  const BeamLayout full = centredLayout(360, 2.0 * M_PI);  // the simulator's own layout
  EXPECT_NEAR(full.angle_min_rad, -M_PI, 1e-12);
  EXPECT_NEAR(full.angle_increment_rad, kDeg, 1e-12);
  EXPECT_THROW(centredLayout(1, M_PI), std::invalid_argument);
  EXPECT_THROW(centredLayout(720, 0.0), std::invalid_argument);
  EXPECT_THROW(centredLayout(720, 7.0), std::invalid_argument);
  EXPECT_THROW(RayLidar(BeamLayout{0, 0.0, 0.01}, 5.0), std::invalid_argument);
  EXPECT_THROW(RayLidar(BeamLayout{10, 0.0, 0.0}, 5.0), std::invalid_argument);
}

TEST(RayLidar, AgreesWithTheAnalyticCasterOnTheSharedDirections) {
  const SimConfig config;
  Lidar analytic(config.lidar);
  RayLidar hokuyo(kHokuyoLike, config.lidar.range_max_m);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(0.5, 29.5), uy(-1.6, 1.6), uz(0.35, 4.5), ua(-0.5, 0.5),
      uyaw(-M_PI, M_PI);
  int compared = 0, hits = 0;
  for (const int id : {1, 4, 9, 103}) {
    World world(config.world, generateLayout(id, config.world, config.vehicle.collision_radius_m), 3);
    for (int pose = 0; pose < 10; ++pose) {
      const Eigen::Vector3d origin(ux(rng), uy(rng), uz(rng));
      const Eigen::Matrix3d r = rpy(ua(rng), ua(rng), uyaw(rng)).toRotationMatrix();
      BeamRanges reference{};
      analytic.castAnalytic(world.space(), origin, r, reference);
      std::vector<double> ranges;
      hokuyo.cast(world.space(), origin, r, ranges);
      ASSERT_EQ(ranges.size(), 720u);
      for (int i = 0; i < 720; i += 8) {
        const double ref = reference[analyticIndex(-135 + 3 * i / 8)];
        ASSERT_EQ(std::isinf(ref), std::isinf(ranges[i])) << "layout " << id << " beam " << i;
        if (!std::isinf(ref)) {
          EXPECT_NEAR(ranges[i], ref, 1e-6) << "layout " << id << " beam " << i;
          ++hits;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 4 * 10 * 90);
  EXPECT_GT(hits, compared / 4);
}

TEST(RayLidar, CastScanSeesTheSimulatorsWorldWithItsLimitsAndNoise) {
  SimConfig config;
  config.lidar.noise_sd_m = 0.0;
  Simulator sim(config);
  sim.reset(2, 8);
  RayLidar hokuyo(kHokuyoLike, config.lidar.range_max_m);
  std::vector<float> ranges;
  for (int k = 0; k < 20; ++k) {
    fly(sim, Setpoint{1.0, 0.2, 0.0, 0.3}, 1);
    sim.castScan(hokuyo, ranges);
    ASSERT_EQ(ranges.size(), 720u);
    for (int i = 0; i < 720; i += 8) {
      const float ref = sim.scan().ranges_m[analyticIndex(-135 + 3 * i / 8)];
      if (std::isinf(ref)) {
        EXPECT_EQ(ranges[i], ref) << "step " << k << " beam " << i;  // the same REP-117 infinity
      } else {
        EXPECT_NEAR(ranges[i], ref, 1e-5) << "step " << k << " beam " << i;
      }
    }
  }
  // With noise: N(0, sd) on the hits, from its own stream.
  config.lidar.noise_sd_m = 0.05;
  Simulator noisy(config);
  noisy.reset(2, 8);
  double sum2 = 0.0;
  int n = 0;
  std::vector<float> clean;
  for (int k = 0; k < 20; ++k) {
    noisy.castScan(hokuyo, ranges);
    sim.reset(2, 8);
    sim.castScan(hokuyo, clean);
    for (size_t i = 0; i < ranges.size(); ++i) {
      if (std::isfinite(ranges[i]) && std::isfinite(clean[i])) {
        sum2 += (ranges[i] - clean[i]) * (ranges[i] - clean[i]);
        ++n;
      }
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.05, 0.005);
}

TEST(RayLidar, TakingOtherScansChangesNothingInTheEpisode) {
  Simulator a(SimConfig{}), b(SimConfig{});
  a.reset(9, 4);
  b.reset(9, 4);
  RayLidar hokuyo(kHokuyoLike, SimConfig{}.lidar.range_max_m);
  std::vector<float> ranges;
  for (int k = 0; k < 40; ++k) {
    const Setpoint sp{1.2, 0.4 * std::sin(0.1 * k), 0.0, 0.0};
    fly(a, sp, 1);
    fly(b, sp, 1);
    b.castScan(hokuyo, ranges);
    ASSERT_EQ(std::memcmp(a.scan().ranges_m.data(), b.scan().ranges_m.data(), sizeof(float) * kNumBeams), 0) << k;
    ASSERT_EQ(a.state().position_m, b.state().position_m) << k;
  }
}

}  // namespace
}  // namespace uav_sim

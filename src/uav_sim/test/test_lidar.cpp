// Lidar: ranges to walls and obstacles at known distances, +inf past everything, -inf under
// range_min, the scan tilting with the vehicle, and the analytic caster agreeing with ODE's rays.
#include "test_util.hpp"

#include "uav_sim/lidar.hpp"
#include "uav_sim/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace uav_sim {
namespace {

constexpr double kSd = 0.01;
int beamAt(double angle_rad) { return static_cast<int>(std::lround((angle_rad + M_PI) / (2.0 * M_PI / kNumBeams))) % kNumBeams; }
double beamAngle(int i) { return -M_PI + i * 2.0 * M_PI / kNumBeams; }

// Median of five fresh scans at the vehicle's current pose: single-beam checks at 3 sd then
// test the geometry, not the luck of one noise draw.
double range(Simulator& sim, double angle_rad) {
  const VehicleState s = sim.state();
  std::array<float, 5> r{};
  for (float& x : r) {
    sim.placeVehicle(s);
    x = sim.scan().ranges_m[beamAt(angle_rad)];
  }
  std::sort(r.begin(), r.end());
  return r[2];
}

TEST(Lidar, RangesToWallsAgreeWithGeometryWithinThreeSigma) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(10.0, 0.5, 1.5)), 11);
  const LidarScan& scan = sim.scan();
  EXPECT_NEAR(range(sim, M_PI / 2), 1.5, 3 * kSd);    // left wall at y = +2
  EXPECT_NEAR(range(sim, -M_PI / 2), 2.5, 3 * kSd);   // right wall at y = -2
  EXPECT_NEAR(range(sim, M_PI / 4), 1.5 * std::sqrt(2.0), 3 * kSd);
  EXPECT_NEAR(range(sim, -3 * M_PI / 4), 2.5 * std::sqrt(2.0), 3 * kSd);
  // Every beam: the wall distance where it is within range, +inf elsewhere; residual sd ~ 0.01.
  double sum2 = 0.0;
  int n = 0;
  for (int i = 0; i < kNumBeams; ++i) {
    const double s = std::sin(beamAngle(i));
    const double expected = s > 1e-9 ? 1.5 / s : (s < -1e-9 ? 2.5 / -s : INFINITY);
    if (expected > 5.0 - 5 * kSd && expected < 5.0 + 5 * kSd) continue;  // noise decides
    if (expected > 5.0) {
      EXPECT_TRUE(std::isinf(scan.ranges_m[i]) && scan.ranges_m[i] > 0) << "beam " << i;
    } else {
      EXPECT_NEAR(scan.ranges_m[i], expected, 5 * kSd) << "beam " << i;
      sum2 += (scan.ranges_m[i] - expected) * (scan.ranges_m[i] - expected);
      ++n;
    }
  }
  ASSERT_GT(n, 200);
  EXPECT_NEAR(std::sqrt(sum2 / n), kSd, 0.2 * kSd);
}

TEST(Lidar, ObstaclesPlacedAtKnownDistancesAreSeenThere) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5));
  ep.layout.obstacles = {cylinder(12.0, 0.0, 0.3), box(10.0, -1.2, 0.3, 0.3), box(8.0, 0.0, 0.5, 0.2, M_PI / 2)};
  Simulator sim(SimConfig{});
  sim.reset(ep, 12);
  EXPECT_NEAR(range(sim, 0.0), 1.7, 3 * kSd);          // cylinder face at x = 11.7
  EXPECT_NEAR(range(sim, -M_PI / 2), 0.9, 3 * kSd);    // box face at y = -0.9
  EXPECT_NEAR(range(sim, -M_PI), 1.8, 3 * kSd);        // rotated box: half 0.2 along x
  EXPECT_NEAR(range(sim, M_PI / 2), 2.0, 3 * kSd);     // the wall, nothing in between
}

TEST(Lidar, BeamPastEveryObstacleReturnsPositiveInfinity) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5));
  ep.layout.obstacles = {cylinder(16.0, 0.0, 0.5), box(10.0, 1.5, 0.2, 0.2)};  // 6 m ahead: beyond range
  Simulator sim(SimConfig{});
  sim.reset(ep, 13);
  for (const double a : {0.0, 0.2, -0.2, M_PI, M_PI - 0.2}) {
    const float r = range(sim, a);
    EXPECT_TRUE(std::isinf(r) && r > 0) << "angle " << a << " range " << r;
  }
  EXPECT_LT(range(sim, M_PI / 2), 2.0);  // the near box is seen
}

TEST(Lidar, RangesUnderRangeMinReportNegativeInfinity) {
  CustomEpisode ep = emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5));
  ep.layout.obstacles = {box(10.0, 1.0, 0.2, 0.2)};
  Simulator sim(SimConfig{});
  sim.reset(ep, 14);
  VehicleState s = sim.state();
  s.position_m = Eigen::Vector3d(10.0, 0.77, 1.5);  // 0.03 m from the box face (inside the sphere)
  sim.placeVehicle(s);
  const float r = range(sim, M_PI / 2);
  EXPECT_TRUE(std::isinf(r) && r < 0) << r;
}

TEST(Lidar, ScanOfATiltedVehicleTiltsWithIt) {
  Simulator sim(SimConfig{});
  sim.reset(emptyCorridor(Eigen::Vector3d(10.0, 0.0, 1.5)), 15);
  EXPECT_NEAR(range(sim, M_PI / 2), 2.0, 3 * kSd);
  EXPECT_TRUE(std::isinf(range(sim, 0.0)));

  VehicleState s = sim.state();
  s.orientation = rpy(30.0 * M_PI / 180.0, 0.0, 0.0);  // roll: the +y beam climbs
  sim.placeVehicle(s);
  EXPECT_NEAR(range(sim, M_PI / 2), 2.0 / std::cos(M_PI / 6), 3 * kSd);
  EXPECT_NEAR(range(sim, -M_PI / 2), 2.0 / std::cos(M_PI / 6), 3 * kSd);  // dips, meets the wall

  s.orientation = rpy(50.0 * M_PI / 180.0, 0.0, 0.0);  // steeper: the -y beam meets the floor first
  sim.placeVehicle(s);
  EXPECT_NEAR(range(sim, -M_PI / 2), 1.5 / std::sin(50.0 * M_PI / 180.0), 3 * kSd);

  s.orientation = rpy(0.0, 30.0 * M_PI / 180.0, 0.0);  // nose down: the forward beam meets the floor
  sim.placeVehicle(s);
  EXPECT_NEAR(range(sim, 0.0), 1.5 / std::sin(M_PI / 6), 3 * kSd);
  EXPECT_TRUE(std::isinf(range(sim, M_PI)));  // the rear beam climbs, sees nothing
}

TEST(Lidar, NoiseIsZeroMeanGaussianWithTheConfiguredSd) {
  LidarParams params;
  params.noise_sd_m = 0.05;
  Lidar lidar(params);
  BeamRanges truth;
  truth.fill(2.0);
  std::mt19937_64 rng(7);
  LidarScan scan;
  double sum = 0.0, sum2 = 0.0;
  int n = 0, beyond_2sd = 0, beyond_3sd = 0;
  for (int k = 0; k < 400; ++k) {  // 144,000 draws
    lidar.finishScan(truth, rng, 0.0, scan);
    for (const float r : scan.ranges_m) {
      const double z = (r - 2.0) / params.noise_sd_m;
      sum += z;
      sum2 += z * z;
      beyond_2sd += std::abs(z) > 2.0;
      beyond_3sd += std::abs(z) > 3.0;
      ++n;
    }
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(var, 1.0, 0.015);
  EXPECT_NEAR(static_cast<double>(beyond_2sd) / n, 0.0455, 0.003);   // normal tails, not uniform ones
  EXPECT_NEAR(static_cast<double>(beyond_3sd) / n, 0.0027, 0.0006);
  EXPECT_EQ(scan.stamp_s, 0.0);
}

TEST(Lidar, AnalyticCasterAgreesWithOdeRaysBeamByBeam) {
  const SimConfig config;
  Lidar lidar(config.lidar);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ux(0.5, 29.5), uy(-1.6, 1.6), uz(0.35, 4.5), ua(-0.7, 0.7),
      uyaw(-M_PI, M_PI);
  int compared = 0, hits = 0;
  for (const int id : {0, 2, 3, 5, 7, 10, 101, 104}) {
    World world(config.world, generateLayout(id, config.world, config.vehicle.collision_radius_m), 5);
    for (int m = 0; m < 7; ++m) world.advanceMovers(0.05 * m);  // movers off their start
    for (int pose = 0; pose < 12; ++pose) {
      const Eigen::Vector3d origin(ux(rng), uy(rng), uz(rng));
      const Eigen::Matrix3d r = rpy(ua(rng), ua(rng), uyaw(rng)).toRotationMatrix();
      BeamRanges analytic{}, ode{};
      lidar.castAnalytic(world.space(), origin, r, analytic);
      lidar.castOdeRays(world.space(), origin, r, ode);
      for (int i = 0; i < kNumBeams; ++i) {
        ASSERT_EQ(std::isinf(analytic[i]), std::isinf(ode[i]))
            << "layout " << id << " pose " << pose << " beam " << i << ": " << analytic[i] << " vs " << ode[i];
        if (!std::isinf(ode[i])) {
          EXPECT_NEAR(analytic[i], ode[i], 1e-6) << "layout " << id << " beam " << i;
          ++hits;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 8 * 12 * kNumBeams);
  EXPECT_GT(hits, compared / 4);  // the comparison covered many real hits, not only misses
}

TEST(Lidar, OdeRayCasterCanDriveTheSimulatorWithTheSameScans) {
  SimConfig analytic_cfg, ode_cfg;
  ode_cfg.lidar.caster = LidarCaster::kOdeRays;
  Simulator a(analytic_cfg), b(ode_cfg);
  a.reset(3, 21);
  b.reset(3, 21);
  for (int k = 0; k < 30; ++k) {
    fly(a, Setpoint{1.0, 0.3, 0.0, 0.2}, 1);
    fly(b, Setpoint{1.0, 0.3, 0.0, 0.2}, 1);
    for (int i = 0; i < kNumBeams; ++i) {
      const float ra = a.scan().ranges_m[i], rb = b.scan().ranges_m[i];
      if (std::isinf(ra) || std::isinf(rb)) {
        ASSERT_EQ(ra, rb) << "step " << k << " beam " << i;
      } else {
        ASSERT_NEAR(ra, rb, 1e-5) << "step " << k << " beam " << i;
      }
    }
  }
}

}  // namespace
}  // namespace uav_sim

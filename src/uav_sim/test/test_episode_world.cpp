// Simulator::setEpisodeWorldParams: taken at the next reset only, equal to configuring the same
// values, validated (nothing changes on a refusal), forwarded by BatchSimulator.
#include "test_util.hpp"

#include "uav_sim/batch_simulator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace uav_sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

EpisodeWorldParams changed() {
  EpisodeWorldParams p;
  p.obstacle_density_per_m2 = 0.1;
  p.moving_obstacle_count = 3;
  p.moving_obstacle_speed_mps = 2.0;
  p.lidar_noise_sd_m = 0.05;
  return p;
}

SimConfig configuredWith(const EpisodeWorldParams& p) {
  SimConfig c;
  c.world.obstacle_density_per_m2 = p.obstacle_density_per_m2;
  c.world.moving_obstacle_count = p.moving_obstacle_count;
  c.world.moving_obstacle_speed_mps = p.moving_obstacle_speed_mps;
  c.lidar.noise_sd_m = p.lidar_noise_sd_m;
  return c;
}

bool sameParams(const EpisodeWorldParams& a, const EpisodeWorldParams& b) {
  return a.obstacle_density_per_m2 == b.obstacle_density_per_m2 &&
         a.moving_obstacle_count == b.moving_obstacle_count &&
         a.moving_obstacle_speed_mps == b.moving_obstacle_speed_mps && a.lidar_noise_sd_m == b.lidar_noise_sd_m;
}

bool sameScan(const LidarScan& a, const LidarScan& b) {
  return std::memcmp(a.ranges_m.data(), b.ranges_m.data(), sizeof(float) * kNumBeams) == 0;
}

// Largest |dy| / dt of any mover over one control step (movers move along y only).
double moverSpeed(Simulator& sim) {
  const auto before = sim.moverPositions_m();
  sim.setSetpoint(Setpoint{});
  sim.step();
  const auto after = sim.moverPositions_m();
  double v = 0.0;
  for (size_t i = 0; i < before.size(); ++i) v = std::max(v, std::abs(after[i].y() - before[i].y()));
  return v * sim.config().control_rate_hz;
}

TEST(EpisodeWorld, TakesEffectAtTheNextResetNeverMidEpisode) {
  Simulator sim(SimConfig{});
  sim.reset(7, 5);
  const size_t obstacles = sim.layout().obstacles.size();
  ASSERT_EQ(sim.layout().movers.size(), 6u);
  sim.setEpisodeWorldParams(changed());
  EXPECT_TRUE(sameParams(sim.nextEpisodeWorldParams(), changed()));
  // The running episode keeps its layout, mover speed and noise.
  EXPECT_EQ(sim.layout().movers.size(), 6u);
  EXPECT_EQ(sim.layout().obstacles.size(), obstacles);
  EXPECT_EQ(sim.config().lidar.noise_sd_m, 0.01);
  EXPECT_NEAR(moverSpeed(sim), 1.0, 1e-9);

  sim.reset(7, 5);
  EXPECT_EQ(sim.layout().movers.size(), 3u);
  EXPECT_EQ(sim.layout().obstacles.size(), 12u);  // 0.1 / m^2 x 30 x 4 m
  EXPECT_EQ(sim.config().world.moving_obstacle_speed_mps, 2.0);
  EXPECT_EQ(sim.config().lidar.noise_sd_m, 0.05);
  EXPECT_NEAR(moverSpeed(sim), 2.0, 1e-9);
}

TEST(EpisodeWorld, AResetAfterSettingEqualsASimulatorConfiguredSo) {
  for (const int layout : {3, 9, 101}) {
    Simulator reconfigured(SimConfig{});
    reconfigured.reset(layout, 11);  // caches the layout with the old parameters
    reconfigured.setEpisodeWorldParams(changed());
    reconfigured.reset(layout, 11);
    Simulator configured(configuredWith(changed()));
    configured.reset(layout, 11);
    EXPECT_TRUE(sameScan(reconfigured.scan(), configured.scan())) << layout;
    for (int k = 0; k < 40; ++k) {
      const Setpoint sp{1.0, 0.3 * std::sin(0.2 * k), 0.0, 0.0};
      reconfigured.setSetpoint(sp);
      configured.setSetpoint(sp);
      reconfigured.step();
      configured.step();
    }
    EXPECT_TRUE(sameScan(reconfigured.scan(), configured.scan())) << layout;
    EXPECT_EQ(reconfigured.state().position_m, configured.state().position_m) << layout;
    ASSERT_EQ(reconfigured.moverPositions_m().size(), configured.moverPositions_m().size());
    for (size_t i = 0; i < configured.moverPositions_m().size(); ++i) {
      EXPECT_EQ(reconfigured.moverPositions_m()[i], configured.moverPositions_m()[i]) << layout;
    }
  }
}

TEST(EpisodeWorld, RestoringTheParametersRestoresTheLayouts) {
  Simulator sim(SimConfig{});
  sim.reset(9, 2);
  const Layout before = sim.layout();
  sim.setEpisodeWorldParams(changed());
  sim.reset(9, 2);
  sim.setEpisodeWorldParams(episodeWorldParams(SimConfig{}));
  sim.reset(9, 2);
  ASSERT_EQ(sim.layout().obstacles.size(), before.obstacles.size());
  ASSERT_EQ(sim.layout().movers.size(), before.movers.size());
  for (size_t i = 0; i < before.obstacles.size(); ++i) {
    EXPECT_EQ(sim.layout().obstacles[i].center_m, before.obstacles[i].center_m);
  }
  for (size_t i = 0; i < before.movers.size(); ++i) EXPECT_EQ(sim.layout().movers[i].x_m, before.movers[i].x_m);
}

TEST(EpisodeWorld, OutOfRangeValuesAreRefusedAndNothingChanges) {
  struct Case {
    const char* field;
    void (*set)(EpisodeWorldParams&);
  };
  const Case cases[] = {
      {"obstacle_density_per_m2", [](EpisodeWorldParams& p) { p.obstacle_density_per_m2 = -0.01; }},
      {"obstacle_density_per_m2", [](EpisodeWorldParams& p) { p.obstacle_density_per_m2 = 0.21; }},
      {"obstacle_density_per_m2", [](EpisodeWorldParams& p) { p.obstacle_density_per_m2 = kNaN; }},
      {"moving_obstacle_count", [](EpisodeWorldParams& p) { p.moving_obstacle_count = -1; }},
      {"moving_obstacle_count", [](EpisodeWorldParams& p) { p.moving_obstacle_count = 21; }},
      {"moving_obstacle_speed_mps", [](EpisodeWorldParams& p) { p.moving_obstacle_speed_mps = -1.0; }},
      {"moving_obstacle_speed_mps", [](EpisodeWorldParams& p) { p.moving_obstacle_speed_mps = 3.5; }},
      {"moving_obstacle_speed_mps", [](EpisodeWorldParams& p) { p.moving_obstacle_speed_mps = kNaN; }},
      {"lidar_noise_sd_m", [](EpisodeWorldParams& p) { p.lidar_noise_sd_m = -0.001; }},
      {"lidar_noise_sd_m", [](EpisodeWorldParams& p) {
         p.lidar_noise_sd_m = std::numeric_limits<double>::infinity();
       }},
  };
  Simulator sim(SimConfig{});
  sim.setEpisodeWorldParams(changed());
  for (const Case& c : cases) {
    EpisodeWorldParams p = changed();
    c.set(p);
    try {
      sim.setEpisodeWorldParams(p);
      ADD_FAILURE() << c.field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("must be in [0, "), std::string::npos) << e.what();
    }
    EXPECT_TRUE(sameParams(sim.nextEpisodeWorldParams(), changed())) << c.field;
  }
  sim.reset(8, 1);
  EXPECT_EQ(sim.layout().movers.size(), 3u);
  // The limits themselves are accepted.
  EpisodeWorldParams max{kMaxObstacleDensity_per_m2, kMaxMovingObstacles, kMaxMoverSpeed_mps, kMaxLidarNoiseSd_m};
  EXPECT_NO_THROW(sim.setEpisodeWorldParams(max));
  EXPECT_NO_THROW(sim.setEpisodeWorldParams(EpisodeWorldParams{0.0, 0, 0.0, 0.0}));
}

TEST(EpisodeWorld, TheConfigurationIsHeldToTheSameRanges) {
  SimConfig c;
  c.world.moving_obstacle_count = kMaxMovingObstacles + 1;
  EXPECT_THROW(Simulator{c}, std::invalid_argument);
  c = SimConfig{};
  c.lidar.noise_sd_m = kNaN;
  EXPECT_THROW(Simulator{c}, std::invalid_argument);
}

TEST(EpisodeWorld, EveryLayoutHasAFreePathAtTheLimits) {
  // generateLayout throws if no draw leaves a path; the limits must never make a reset throw.
  WorldParams w = SimConfig{}.world;
  w.obstacle_density_per_m2 = kMaxObstacleDensity_per_m2;
  w.moving_obstacle_count = kMaxMovingObstacles;
  const double radius = SimConfig{}.vehicle.collision_radius_m;
  for (int id = 0; id < 12; ++id) EXPECT_NO_THROW(generateLayout(id, w, radius)) << id;
  for (int id = 100; id < 120; ++id) EXPECT_NO_THROW(generateLayout(id, w, radius)) << id;
}

TEST(EpisodeWorld, BatchSimulatorForwardsToEveryEnvironmentOrToNone) {
  BatchSimulator batch(SimConfig{}, 3, {7}, 1);
  EpisodeWorldParams bad = changed();
  bad.moving_obstacle_speed_mps = kNaN;
  EXPECT_THROW(batch.setEpisodeWorldParams(bad), std::invalid_argument);
  for (int i = 0; i < batch.size(); ++i) {
    EXPECT_TRUE(sameParams(batch.env(i).nextEpisodeWorldParams(), episodeWorldParams(SimConfig{}))) << i;
  }
  batch.setEpisodeWorldParams(changed());
  for (int i = 0; i < batch.size(); ++i) {
    EXPECT_TRUE(sameParams(batch.env(i).nextEpisodeWorldParams(), changed())) << i;
    EXPECT_EQ(batch.env(i).layout().movers.size(), 6u) << i;  // the running episodes go on
  }
}

}  // namespace
}  // namespace uav_sim

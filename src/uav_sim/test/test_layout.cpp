// Layout families: clear start and goal, a free path for the inflated vehicle, reproducibility,
// the path checker itself, movers' lanes and motion, id validation.
#include "test_util.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace uav_sim {
namespace {

const SimConfig kConfig;
const double kRadius = kConfig.vehicle.collision_radius_m;

std::vector<int> layoutsUnderTest() {
  std::vector<int> ids;
  for (int id = 0; id < 12; ++id) ids.push_back(id);
  for (int id = 100; id < 140; ++id) ids.push_back(id);  // a sample of the unseen family
  return ids;
}

bool sameObstacles(const std::vector<Obstacle>& a, const std::vector<Obstacle>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].shape != b[i].shape || a[i].center_m != b[i].center_m || a[i].half_extents_m != b[i].half_extents_m ||
        a[i].radius_m != b[i].radius_m || a[i].yaw_rad != b[i].yaw_rad) {
      return false;
    }
  }
  return true;
}

TEST(Layout, EveryGeneratedLayoutHasAClearStartAClearGoalAndAFreePath) {
  const WorldParams& w = kConfig.world;
  const double clearance = kRadius + kPathMargin_m;
  for (const int id : layoutsUnderTest()) {
    const Layout layout = generateLayout(id, w, kRadius);
    EXPECT_EQ(layout.id, id);
    EXPECT_EQ(layout.obstacles.size(), 6u) << "layout " << id;  // 0.05 /m^2 * 120 m^2
    EXPECT_TRUE(hasFreePath(layout.obstacles, w, clearance, {w.start_x_m, 0.0}, {w.goal_x_m, 0.0}))
        << "layout " << id;
    for (const Obstacle& o : layout.obstacles) {
      // Every possible start and goal (any jittered y) is clear of every obstacle.
      for (double y = -kEndpointJitterY_m; y <= kEndpointJitterY_m + 1e-9; y += 0.1) {
        EXPECT_GT(o.signedDistance_m({w.start_x_m, y}), clearance) << "layout " << id;
        EXPECT_GT(o.signedDistance_m({w.goal_x_m, y}), clearance) << "layout " << id;
      }
    }
    for (const MovingObstacle& m : layout.movers) {
      EXPECT_GT(m.x_m - m.radius_m, w.start_x_m + clearance) << "layout " << id;
      EXPECT_LT(m.x_m + m.radius_m, w.goal_x_m - clearance) << "layout " << id;
      EXPECT_NEAR(m.y_max_m, 0.5 * w.width_m - kMoverWallClearance_m - m.radius_m, 1e-12);
      EXPECT_NEAR(m.y_min_m, -m.y_max_m, 1e-12);
    }
    EXPECT_EQ(layout.movers.size(), isDynamicLayout(id) ? static_cast<size_t>(w.moving_obstacle_count) : 0u);
  }
}

TEST(Layout, FamiliesAreReproducibleDistinctAndShareStaticsWithTheirDynamicTwin) {
  const WorldParams& w = kConfig.world;
  for (int id = 0; id < kNumStaticLayouts; ++id) {
    const Layout a = generateLayout(id, w, kRadius);
    EXPECT_TRUE(sameObstacles(a.obstacles, generateLayout(id, w, kRadius).obstacles));
    EXPECT_TRUE(sameObstacles(a.obstacles, generateLayout(id + kFirstDynamicLayout, w, kRadius).obstacles));
    for (int other = id + 1; other < kNumStaticLayouts; ++other) {
      EXPECT_FALSE(sameObstacles(a.obstacles, generateLayout(other, w, kRadius).obstacles));
    }
    for (int unseen = 100; unseen < 110; ++unseen) {
      EXPECT_FALSE(sameObstacles(a.obstacles, generateLayout(unseen, w, kRadius).obstacles));
    }
  }
  EXPECT_FALSE(isDynamicLayout(100));
  EXPECT_TRUE(isDynamicLayout(101));
  EXPECT_FALSE(isDynamicLayout(5));
  EXPECT_TRUE(isDynamicLayout(6));
}

TEST(Layout, ObstacleDensityScalesTheObstacleCount) {
  WorldParams w = kConfig.world;
  w.obstacle_density_per_m2 = 0.1;
  EXPECT_EQ(generateLayout(3, w, kRadius).obstacles.size(), 12u);
  w.obstacle_density_per_m2 = 0.0;
  EXPECT_TRUE(generateLayout(3, w, kRadius).obstacles.empty());
}

TEST(Layout, PathCheckerFindsBlockedAndOpenCorridors) {
  const WorldParams& w = kConfig.world;
  const double inflate = kRadius + kPathMargin_m;
  // A full-width barrier of boxes at x = 15.
  std::vector<Obstacle> barrier = {box(15.0, -1.5, 0.3, 0.5), box(15.0, -0.5, 0.3, 0.5), box(15.0, 0.5, 0.3, 0.5),
                                   box(15.0, 1.5, 0.3, 0.5)};
  EXPECT_FALSE(hasFreePath(barrier, w, inflate, {1.5, 0.0}, {28.5, 0.0}));
  // Remove one box: a 1 m gap, wider than the inflated vehicle (0.8 m).
  barrier.erase(barrier.begin() + 1);
  EXPECT_TRUE(hasFreePath(barrier, w, inflate, {1.5, 0.0}, {28.5, 0.0}));
  // The same gap is too narrow for a vehicle inflated to 0.55 m radius.
  EXPECT_FALSE(hasFreePath(barrier, w, 0.55, {1.5, 0.0}, {28.5, 0.0}));
}

TEST(Layout, InvalidLayoutIdsAreRejected) {
  Simulator sim(kConfig);
  for (const int id : {-1, 12, 50, 99}) {
    EXPECT_FALSE(isValidLayout(id));
    EXPECT_THROW(sim.reset(id, 0), std::invalid_argument) << id;
  }
  EXPECT_TRUE(isValidLayout(0) && isValidLayout(11) && isValidLayout(100) && isValidLayout(12345));
}

TEST(Layout, MoversBounceBetweenTheirLimitsAtTheConfiguredSpeed) {
  SimConfig config;
  config.world.moving_obstacle_speed_mps = 1.5;
  Simulator sim(config);
  sim.reset(7, 3);
  const Layout& layout = sim.layout();
  ASSERT_EQ(layout.movers.size(), 6u);
  std::vector<Eigen::Vector2d> prev = sim.moverPositions_m();
  std::vector<int> bounces(prev.size(), 0);
  std::vector<double> last_dy(prev.size(), 0.0);
  for (int k = 0; k < 100; ++k) {  // 5 s
    sim.setSetpoint(Setpoint{});
    ASSERT_FALSE(sim.step().done());
    const std::vector<Eigen::Vector2d> now = sim.moverPositions_m();
    for (size_t i = 0; i < now.size(); ++i) {
      const MovingObstacle& m = layout.movers[i];
      EXPECT_EQ(now[i].x(), m.x_m);
      EXPECT_GE(now[i].y(), m.y_min_m - 1e-9);
      EXPECT_LE(now[i].y(), m.y_max_m + 1e-9);
      const double dy = now[i].y() - prev[i].y();
      EXPECT_LE(std::abs(dy), 1.5 * 0.05 + 1e-9);
      if (last_dy[i] * dy < 0.0) {
        ++bounces[i];
      }
      const double margin = 1.5 * 0.05;
      const bool away_from_limits = std::min(prev[i].y(), now[i].y()) > m.y_min_m + margin &&
                                    std::max(prev[i].y(), now[i].y()) < m.y_max_m - margin;
      if (away_from_limits) {
        EXPECT_NEAR(std::abs(dy), 1.5 * 0.05, 1e-9);
      }
      last_dy[i] = dy;
    }
    prev = now;
  }
  // 5 s at 1.5 m/s = 7.5 m over a 2.6 m span: every mover turned around at least twice.
  for (const int b : bounces) EXPECT_GE(b, 2);
}

}  // namespace
}  // namespace uav_sim

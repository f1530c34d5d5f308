// Scene markers: the obstacles drawn are the layout's (count, shape, pose, size), checked by
// probing each drawn footprint against the obstacle's own signed distance, for a static and a
// dynamic layout; the corridor, the mover lanes and positions, and the goal sphere.
#include "test_util.hpp"
#include "uav_sim/scene_markers.hpp"
#include "uav_sim/world.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace uav_sim {
namespace {

const SimConfig kConfig;
constexpr double kProbe_m = 0.01;  // probes this far inside / outside a drawn footprint edge

std::vector<MarkerSpec> inNs(const std::vector<MarkerSpec>& markers, const std::string& ns) {
  std::vector<MarkerSpec> out;
  for (const MarkerSpec& m : markers) {
    if (m.ns == ns) out.push_back(m);
  }
  return out;
}

// Points of the drawn footprint's outline, pulled `offset_m` outwards (< 0: inwards).
std::vector<Eigen::Vector2d> outline(const MarkerSpec& m, double offset_m) {
  std::vector<Eigen::Vector2d> points;
  const Eigen::Vector2d c = m.position_m.head<2>();
  if (m.shape == MarkerShape::kCube) {
    const Eigen::Rotation2Dd rot(m.yaw_rad);
    const double hx = 0.5 * m.scale_m.x(), hy = 0.5 * m.scale_m.y();
    for (const double s : {-1.0, 1.0}) {  // edge midpoints, local x and y
      points.push_back(c + rot * Eigen::Vector2d(s * (hx + offset_m), 0.0));
      points.push_back(c + rot * Eigen::Vector2d(0.0, s * (hy + offset_m)));
    }
  } else {
    const double r = 0.5 * m.scale_m.x() + offset_m;
    for (int k = 0; k < 8; ++k) {
      const double a = k * M_PI / 4.0;
      points.push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  return points;
}

void expectObstaclesMatch(const std::vector<MarkerSpec>& markers, const Layout& layout) {
  const std::vector<MarkerSpec> drawn = inNs(markers, kObstacleNs);
  ASSERT_EQ(drawn.size(), layout.obstacles.size());
  int boxes = 0;
  for (size_t i = 0; i < drawn.size(); ++i) {
    const MarkerSpec& m = drawn[i];
    const Obstacle& o = layout.obstacles[i];
    SCOPED_TRACE("layout " + std::to_string(layout.id) + " obstacle " + std::to_string(i));
    EXPECT_EQ(m.id, static_cast<int>(i));
    const bool box = o.shape == ObstacleShape::kBox;
    boxes += box;
    EXPECT_EQ(m.shape, box ? MarkerShape::kCube : MarkerShape::kCylinder);
    EXPECT_DOUBLE_EQ(m.scale_m.z(), kConfig.world.height_m);     // floor to roof
    EXPECT_DOUBLE_EQ(m.position_m.z(), 0.5 * kConfig.world.height_m);
    if (!box) {
      EXPECT_DOUBLE_EQ(m.scale_m.x(), m.scale_m.y());
    }
    for (const Eigen::Vector2d& p : outline(m, -kProbe_m)) EXPECT_LT(o.signedDistance_m(p), 0.0);
    for (const Eigen::Vector2d& p : outline(m, kProbe_m)) {
      EXPECT_GT(o.signedDistance_m(p), 0.5 * kProbe_m);
      EXPECT_LT(o.signedDistance_m(p), 1.5 * kProbe_m);  // on the footprint's edge, not beyond it
    }
  }
  EXPECT_GT(boxes, 0);  // the layouts under test mix both shapes
  EXPECT_LT(boxes, static_cast<int>(drawn.size()));
}

void expectCorridorAndGoal(const std::vector<MarkerSpec>& markers, const Eigen::Vector3d& goal) {
  const WorldParams& w = kConfig.world;
  const std::vector<MarkerSpec> corridor = inNs(markers, kCorridorNs);
  ASSERT_EQ(corridor.size(), 3u);
  EXPECT_NEAR(corridor[0].position_m.z() + 0.5 * corridor[0].scale_m.z(), 0.0, 1e-12);  // floor top at z = 0
  EXPECT_DOUBLE_EQ(corridor[0].scale_m.x(), w.length_m);
  for (int k = 1; k <= 2; ++k) {
    const MarkerSpec& wall = corridor[k];
    const double side = k == 1 ? -1.0 : 1.0;
    EXPECT_NEAR(side * (wall.position_m.y() - side * 0.5 * wall.scale_m.y()), 0.5 * w.width_m, 1e-12);  // inner face
    EXPECT_DOUBLE_EQ(wall.scale_m.y(), kWallThickness_m);
    EXPECT_NEAR(wall.position_m.x() - 0.5 * wall.scale_m.x(), 0.0, 1e-12);
    EXPECT_NEAR(wall.position_m.x() + 0.5 * wall.scale_m.x(), w.length_m, 1e-12);
    EXPECT_DOUBLE_EQ(wall.scale_m.z(), w.height_m);
  }
  const std::vector<MarkerSpec> goals = inNs(markers, kGoalNs);
  ASSERT_EQ(goals.size(), 1u);
  EXPECT_EQ(goals[0].shape, MarkerShape::kSphere);
  EXPECT_EQ(goals[0].position_m, goal);
  EXPECT_DOUBLE_EQ(goals[0].scale_m.x(), 2.0 * kConfig.reward.goal_radius_m);
}

TEST(SceneMarkers, StaticLayoutObstaclesMatchTheLayout) {
  Simulator sim(kConfig);
  const EpisodeStart e = sim.reset(3, 4);  // odd: rotated boxes, and cylinders
  ASSERT_TRUE(sim.layout().movers.empty());
  const auto markers = sceneMarkers(kConfig.world, sim.layout(), e.goal_m, kConfig.reward.goal_radius_m);
  expectObstaclesMatch(markers, sim.layout());
  expectCorridorAndGoal(markers, e.goal_m);
  EXPECT_TRUE(inNs(markers, kMoverLaneNs).empty());
  EXPECT_EQ(markers.size(), sim.layout().obstacles.size() + 4);
  int rotated = 0;  // odd layouts rotate their boxes: the yaw must reach the drawing
  for (const MarkerSpec& m : inNs(markers, kObstacleNs)) rotated += m.shape == MarkerShape::kCube && m.yaw_rad != 0.0;
  EXPECT_GT(rotated, 0);
}

TEST(SceneMarkers, DynamicLayoutObstaclesLanesAndMoversMatchTheLayout) {
  Simulator sim(kConfig);
  const EpisodeStart e = sim.reset(9, 5);  // layout 3's obstacles plus movers
  const Layout& layout = sim.layout();
  ASSERT_EQ(layout.movers.size(), static_cast<size_t>(kConfig.world.moving_obstacle_count));
  const auto markers = sceneMarkers(kConfig.world, layout, e.goal_m, kConfig.reward.goal_radius_m);
  expectObstaclesMatch(markers, layout);
  expectCorridorAndGoal(markers, e.goal_m);

  const std::vector<MarkerSpec> lanes = inNs(markers, kMoverLaneNs);
  ASSERT_EQ(lanes.size(), 1u);
  EXPECT_EQ(lanes[0].shape, MarkerShape::kLineList);
  ASSERT_EQ(lanes[0].points_m.size(), 2 * layout.movers.size());
  for (size_t i = 0; i < layout.movers.size(); ++i) {
    EXPECT_EQ(lanes[0].points_m[2 * i], Eigen::Vector3d(layout.movers[i].x_m, layout.movers[i].y_min_m, 0.0));
    EXPECT_EQ(lanes[0].points_m[2 * i + 1], Eigen::Vector3d(layout.movers[i].x_m, layout.movers[i].y_max_m, 0.0));
  }

  fly(sim, Setpoint{}, 20);  // the movers move on
  const std::vector<Eigen::Vector2d> at = sim.moverPositions_m();
  const std::vector<MarkerSpec> movers = moverMarkers(kConfig.world, layout, at);
  ASSERT_EQ(movers.size(), layout.movers.size());
  for (size_t i = 0; i < movers.size(); ++i) {
    EXPECT_EQ(movers[i].ns, kMoverNs);
    EXPECT_EQ(movers[i].shape, MarkerShape::kCylinder);
    EXPECT_EQ(movers[i].position_m.head<2>(), at[i]);
    EXPECT_DOUBLE_EQ(movers[i].position_m.x(), layout.movers[i].x_m);
    EXPECT_DOUBLE_EQ(movers[i].scale_m.x(), 2.0 * layout.movers[i].radius_m);
    EXPECT_DOUBLE_EQ(movers[i].scale_m.z(), kConfig.world.height_m);
  }
  EXPECT_THROW(moverMarkers(kConfig.world, layout, {}), std::invalid_argument);
}

}  // namespace
}  // namespace uav_sim

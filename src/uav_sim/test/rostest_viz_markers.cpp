// rostest against a real uav_sim_node (viz_markers.test, realtime, layout 3): the latched
// viz/scene MarkerArray holds the layout's obstacles (count, shape, pose, yaw, size, frame), is
// republished for every episode (reset_episode to a dynamic and a static layout), carries the
// goal of the episode and the stamp of its step 0; viz/movers shows the movers on their lanes;
// viz/path restarts with the episode and follows the odometry.
#include "param_adapter.hpp"
#include "uav_sim/layout.hpp"
#include "uav_sim/scene_markers.hpp"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <uav_nav_msgs/ResetEpisode.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace uav_sim {
namespace {

using visualization_msgs::Marker;
using visualization_msgs::MarkerArray;

const std::string kNs = "/uav0";
constexpr double kTimeout_s = 20.0;
constexpr double kTol = 1e-9;

// Every message of the vehicle's topics since the start, collected by the spin loop.
struct Topics {
  std::vector<MarkerArray> scenes, movers;
  std::vector<nav_msgs::Path> paths;
  std::vector<uav_nav_msgs::EpisodeStep> episodes;
  std::map<ros::Time, nav_msgs::Odometry> odometry;
  std::vector<ros::Subscriber> subs;

  explicit Topics(ros::NodeHandle& nh) {
    subs.push_back(nh.subscribe<MarkerArray>(kNs + "/viz/scene", 10, [this](const MarkerArray::ConstPtr& m) { scenes.push_back(*m); }));
    subs.push_back(nh.subscribe<MarkerArray>(kNs + "/viz/movers", 100, [this](const MarkerArray::ConstPtr& m) { movers.push_back(*m); }));
    subs.push_back(nh.subscribe<nav_msgs::Path>(kNs + "/viz/path", 100, [this](const nav_msgs::Path::ConstPtr& m) { paths.push_back(*m); }));
    subs.push_back(nh.subscribe<uav_nav_msgs::EpisodeStep>(
        kNs + "/episode", 100, [this](const uav_nav_msgs::EpisodeStep::ConstPtr& m) { episodes.push_back(*m); }));
    subs.push_back(nh.subscribe<nav_msgs::Odometry>(
        kNs + "/mavros/local_position/odom", 100, [this](const nav_msgs::Odometry::ConstPtr& m) { odometry[m->header.stamp] = *m; }));
  }
};

bool spinUntil(const std::function<bool()>& done, double timeout_s = kTimeout_s) {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::ok() && ros::WallTime::now() < deadline) {
    ros::spinOnce();
    if (done()) return true;
    ros::WallDuration(0.005).sleep();
  }
  return false;
}

std::vector<Marker> inNs(const MarkerArray& a, const std::string& ns) {
  std::vector<Marker> out;
  for (const Marker& m : a.markers) {
    if (m.ns == ns && m.action == Marker::ADD) out.push_back(m);
  }
  return out;
}

double yawOf(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

// The node's own configuration, as its launch file loaded it.
SimConfig nodeConfig() { return readSimConfig(ros::NodeHandle(kNs + "/uav_sim")); }

void expectSceneIsLayout(const MarkerArray& scene, int layout_id) {
  const SimConfig config = nodeConfig();
  const Layout layout = generateLayout(layout_id, config.world, config.vehicle.collision_radius_m);
  SCOPED_TRACE("layout " + std::to_string(layout_id));
  ASSERT_FALSE(scene.markers.empty());
  EXPECT_EQ(scene.markers.front().action, Marker::DELETEALL);  // the previous episode's obstacles go
  for (const Marker& m : scene.markers) EXPECT_EQ(m.header.frame_id, "uav0/odom");
  EXPECT_EQ(inNs(scene, kCorridorNs).size(), 3u);

  const std::vector<Marker> drawn = inNs(scene, kObstacleNs);
  ASSERT_EQ(drawn.size(), layout.obstacles.size());
  for (size_t i = 0; i < drawn.size(); ++i) {
    const Marker& m = drawn[i];
    const Obstacle& o = layout.obstacles[i];
    SCOPED_TRACE("obstacle " + std::to_string(i));
    EXPECT_EQ(m.id, static_cast<int>(i));
    EXPECT_NEAR(m.pose.position.x, o.center_m.x(), kTol);
    EXPECT_NEAR(m.pose.position.y, o.center_m.y(), kTol);
    EXPECT_NEAR(m.pose.position.z, 0.5 * config.world.height_m, kTol);
    EXPECT_NEAR(m.scale.z, config.world.height_m, kTol);
    if (o.shape == ObstacleShape::kBox) {
      EXPECT_EQ(m.type, Marker::CUBE);
      EXPECT_NEAR(std::remainder(yawOf(m.pose.orientation) - o.yaw_rad, 2.0 * M_PI), 0.0, 1e-9);
      EXPECT_NEAR(m.scale.x, 2.0 * o.half_extents_m.x(), kTol);
      EXPECT_NEAR(m.scale.y, 2.0 * o.half_extents_m.y(), kTol);
    } else {
      EXPECT_EQ(m.type, Marker::CYLINDER);
      EXPECT_NEAR(m.scale.x, 2.0 * o.radius_m, kTol);
      EXPECT_NEAR(m.scale.y, 2.0 * o.radius_m, kTol);
    }
  }
  const std::vector<Marker> lanes = inNs(scene, kMoverLaneNs);
  if (layout.movers.empty()) {
    EXPECT_TRUE(lanes.empty());
  } else {
    ASSERT_EQ(lanes.size(), 1u);
    ASSERT_EQ(lanes[0].points.size(), 2 * layout.movers.size());
    for (size_t i = 0; i < layout.movers.size(); ++i) {
      EXPECT_NEAR(lanes[0].points[2 * i].x, layout.movers[i].x_m, kTol);
      EXPECT_NEAR(lanes[0].points[2 * i].y, layout.movers[i].y_min_m, kTol);
      EXPECT_NEAR(lanes[0].points[2 * i + 1].y, layout.movers[i].y_max_m, kTol);
    }
  }
}

class VizMarkers : public ::testing::Test {
 protected:
  ros::NodeHandle nh;
  Topics topics{nh};

  uav_nav_msgs::ResetEpisode::Response reset(int layout_id, uint32_t seed) {
    uav_nav_msgs::ResetEpisode srv;
    srv.request.layout_id = layout_id;
    srv.request.seed = seed;
    EXPECT_TRUE(ros::service::call(kNs + "/reset_episode", srv));
    EXPECT_TRUE(srv.response.success) << srv.response.message;
    return srv.response;
  }
  // The scene of the episode that starts with `res`: the scene stamped with its step 0.
  std::optional<MarkerArray> sceneOf(const uav_nav_msgs::ResetEpisode::Response& res, ros::Time* step0) {
    const bool stepped = spinUntil([&] {
      for (const auto& e : topics.episodes) {
        if (e.episode_id == res.episode_id && e.step == 0) *step0 = e.header.stamp;
      }
      return !step0->isZero();
    });
    if (!stepped) return std::nullopt;
    return latest<MarkerArray>(topics.scenes, [&](const MarkerArray& s) {
      return !s.markers.empty() && s.markers.front().header.stamp == *step0;
    });
  }
  // Waits for a message that satisfies pred and returns a copy of it (the vectors grow).
  template <typename M>
  std::optional<M> latest(const std::vector<M>& msgs, const std::function<bool(const M&)>& pred, size_t from = 0) {
    std::optional<M> found;
    spinUntil([&] {
      for (size_t i = from; i < msgs.size(); ++i) {
        if (pred(msgs[i])) found = msgs[i];
      }
      return found.has_value();
    });
    return found;
  }
};

TEST_F(VizMarkers, SceneIsTheLayoutPerEpisodeWithMoversAndPath) {
  ASSERT_TRUE(ros::service::waitForService(kNs + "/reset_episode", ros::Duration(kTimeout_s)));
  ASSERT_TRUE(spinUntil([&] { return !topics.scenes.empty(); })) << "no latched viz/scene";
  expectSceneIsLayout(topics.scenes.front(), 3);  // the launch's layout, delivered by the latch

  // A dynamic layout: its obstacles, lanes, goal and movers.
  const auto dyn = reset(9, 5);
  ros::Time step0;
  std::optional<MarkerArray> scene = sceneOf(dyn, &step0);
  ASSERT_TRUE(scene) << "no viz/scene with the stamp of the new episode's step 0";
  expectSceneIsLayout(*scene, 9);
  const std::vector<Marker> goal = inNs(*scene, kGoalNs);
  ASSERT_EQ(goal.size(), 1u);
  EXPECT_EQ(goal[0].type, Marker::SPHERE);
  EXPECT_NEAR(goal[0].pose.position.x, dyn.goal.x, kTol);
  EXPECT_NEAR(goal[0].pose.position.y, dyn.goal.y, kTol);
  EXPECT_NEAR(goal[0].pose.position.z, dyn.goal.z, kTol);
  EXPECT_NEAR(goal[0].scale.x, 2.0 * nodeConfig().reward.goal_radius_m, kTol);

  const SimConfig config = nodeConfig();
  const Layout layout9 = generateLayout(9, config.world, config.vehicle.collision_radius_m);
  const std::optional<MarkerArray> movers = latest<MarkerArray>(
      topics.movers, [&](const MarkerArray& m) { return !m.markers.empty() && m.markers.front().header.stamp > step0; });
  ASSERT_TRUE(movers) << "no viz/movers of the dynamic episode";
  const std::vector<Marker> cylinders = inNs(*movers, kMoverNs);
  ASSERT_EQ(cylinders.size(), layout9.movers.size());
  for (size_t i = 0; i < cylinders.size(); ++i) {
    const MovingObstacle& mv = layout9.movers[i];
    EXPECT_EQ(cylinders[i].type, Marker::CYLINDER);
    EXPECT_NEAR(cylinders[i].pose.position.x, mv.x_m, kTol);
    EXPECT_GE(cylinders[i].pose.position.y, mv.y_min_m - 1e-6);
    EXPECT_LE(cylinders[i].pose.position.y, mv.y_max_m + 1e-6);
    EXPECT_NEAR(cylinders[i].scale.x, 2.0 * mv.radius_m, kTol);
  }

  // The path restarts with the episode and its poses are the odometry's.
  const std::optional<nav_msgs::Path> path = latest<nav_msgs::Path>(topics.paths, [&](const nav_msgs::Path& p) {
    return p.poses.size() >= 5 && p.poses.front().header.stamp == step0;
  });
  ASSERT_TRUE(path) << "no viz/path that starts at the new episode's step 0";
  EXPECT_EQ(path->header.frame_id, "uav0/odom");
  for (const auto& pose : path->poses) {
    const auto odom = topics.odometry.find(pose.header.stamp);
    if (odom == topics.odometry.end()) continue;
    EXPECT_NEAR(pose.pose.position.x, odom->second.pose.pose.position.x, kTol);
    EXPECT_NEAR(pose.pose.position.z, odom->second.pose.pose.position.z, kTol);
  }

  // A static layout again: its scene, and the movers cleared.
  const size_t movers_before = topics.movers.size();
  const auto stat = reset(2, 3);
  step0 = ros::Time();
  scene = sceneOf(stat, &step0);
  ASSERT_TRUE(scene);
  expectSceneIsLayout(*scene, 2);
  EXPECT_TRUE(latest<MarkerArray>(
      topics.movers,
      [](const MarkerArray& m) { return m.markers.size() == 1 && m.markers.front().action == Marker::DELETEALL; },
      movers_before))
      << "the dynamic episode's movers were not cleared";
}

}  // namespace
}  // namespace uav_sim

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "rostest_viz_markers");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}

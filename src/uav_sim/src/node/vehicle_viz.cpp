#include "vehicle_viz.hpp"

#include "marker_conversion.hpp"
#include "uav_sim/scene_markers.hpp"

namespace uav_sim {
namespace {
constexpr uint32_t kQueueSize = 10;
}  // namespace

VehicleViz::VehicleViz(ros::NodeHandle& nh, const std::string& frame_id, double max_rate_hz)
    : frame_id_(frame_id), period_(1.0 / max_rate_hz) {
  scene_pub_ = nh.advertise<visualization_msgs::MarkerArray>("viz/scene", 1, /*latch=*/true);
  movers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("viz/movers", kQueueSize);
  path_pub_ = nh.advertise<nav_msgs::Path>("viz/path", kQueueSize);
  path_msg_.header.frame_id = frame_id_;
}

void VehicleViz::newEpisode() {
  scene_pending_ = true;
  path_msg_.poses.clear();
}

void VehicleViz::publishScene(const Simulator& sim, const ros::Time& stamp) {
  const SimConfig& config = sim.config();
  toMarkerArray(sceneMarkers(config.world, sim.layout(), sim.episode().goal_m, config.reward.goal_radius_m),
                frame_id_, stamp, /*clear_first=*/true, scene_msg_);
  scene_pub_.publish(scene_msg_);
  if (movers_shown_ && sim.layout().movers.empty()) {
    toMarkerArray({}, frame_id_, stamp, /*clear_first=*/true, movers_msg_);
    movers_pub_.publish(movers_msg_);
    movers_shown_ = false;
  }
}

void VehicleViz::publish(const Simulator& sim, const ros::Time& stamp, bool stepped) {
  if (scene_pending_) {
    publishScene(sim, stamp);
    scene_pending_ = false;
  }
  if (stepped && stamp != last_pose_stamp_) {
    last_pose_stamp_ = stamp;
    const VehicleState state = sim.state();
    geometry_msgs::PoseStamped& pose = path_msg_.poses.emplace_back();
    pose.header.frame_id = frame_id_;
    pose.header.stamp = stamp;
    pose.pose.position.x = state.position_m.x();
    pose.pose.position.y = state.position_m.y();
    pose.pose.position.z = state.position_m.z();
    pose.pose.orientation.x = state.orientation.x();
    pose.pose.orientation.y = state.orientation.y();
    pose.pose.orientation.z = state.orientation.z();
    pose.pose.orientation.w = state.orientation.w();
  }
  const ros::WallTime now = ros::WallTime::now();
  if (now < next_publish_ && !sim.lastStep().done()) return;
  next_publish_ = now + period_;
  if (!sim.layout().movers.empty() && movers_pub_.getNumSubscribers() > 0) {
    toMarkerArray(moverMarkers(sim.config().world, sim.layout(), sim.moverPositions_m()), frame_id_, stamp,
                  /*clear_first=*/false, movers_msg_);
    movers_pub_.publish(movers_msg_);
    movers_shown_ = true;
  }
  if (path_pub_.getNumSubscribers() > 0) {
    path_msg_.header.stamp = stamp;
    path_pub_.publish(path_msg_);
  }
}

}  // namespace uav_sim

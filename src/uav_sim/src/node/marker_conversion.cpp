#include "marker_conversion.hpp"

#include <Eigen/Geometry>

namespace uav_sim {
namespace {

int32_t markerType(MarkerShape shape) {
  switch (shape) {
    case MarkerShape::kCube: return visualization_msgs::Marker::CUBE;
    case MarkerShape::kCylinder: return visualization_msgs::Marker::CYLINDER;
    case MarkerShape::kSphere: return visualization_msgs::Marker::SPHERE;
    case MarkerShape::kLineList: return visualization_msgs::Marker::LINE_LIST;
  }
  return visualization_msgs::Marker::CUBE;
}

}  // namespace

void toMarkerMsg(const MarkerSpec& spec, const std::string& frame_id, const ros::Time& stamp,
                 visualization_msgs::Marker& out) {
  out.header.frame_id = frame_id;
  out.header.stamp = stamp;
  out.ns = spec.ns;
  out.id = spec.id;
  out.type = markerType(spec.shape);
  out.action = visualization_msgs::Marker::ADD;
  out.pose.position.x = spec.position_m.x();
  out.pose.position.y = spec.position_m.y();
  out.pose.position.z = spec.position_m.z();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(spec.yaw_rad, Eigen::Vector3d::UnitZ()));
  out.pose.orientation.x = q.x();
  out.pose.orientation.y = q.y();
  out.pose.orientation.z = q.z();
  out.pose.orientation.w = q.w();
  out.scale.x = spec.scale_m.x();
  out.scale.y = spec.scale_m.y();
  out.scale.z = spec.scale_m.z();
  out.color.r = spec.color.r;
  out.color.g = spec.color.g;
  out.color.b = spec.color.b;
  out.color.a = spec.color.a;
  out.lifetime = ros::Duration(0.0);
  out.frame_locked = false;
  out.points.resize(spec.points_m.size());
  for (size_t i = 0; i < spec.points_m.size(); ++i) {
    out.points[i].x = spec.points_m[i].x();
    out.points[i].y = spec.points_m[i].y();
    out.points[i].z = spec.points_m[i].z();
  }
}

void toMarkerArray(const std::vector<MarkerSpec>& specs, const std::string& frame_id, const ros::Time& stamp,
                   bool clear_first, visualization_msgs::MarkerArray& out) {
  const size_t offset = clear_first ? 1 : 0;
  out.markers.resize(specs.size() + offset);
  if (clear_first) {
    visualization_msgs::Marker& clear = out.markers.front();
    clear = visualization_msgs::Marker();
    clear.header.frame_id = frame_id;
    clear.header.stamp = stamp;
    clear.action = visualization_msgs::Marker::DELETEALL;
  }
  for (size_t i = 0; i < specs.size(); ++i) toMarkerMsg(specs[i], frame_id, stamp, out.markers[i + offset]);
}

}  // namespace uav_sim

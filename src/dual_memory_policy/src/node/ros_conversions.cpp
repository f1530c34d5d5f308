#include "ros_conversions.hpp"

#include "uav_nav_lcm/reward_terms.hpp"

#include <Eigen/Geometry>

namespace dual_memory_policy {
namespace node {

int64_t receiptNs(const ros::Time& stamp) {
  const ros::Time now = ros::Time::now();
  return stampNs(ros::Time::isSimTime() && stamp > now ? stamp : now);
}

std::string scanError(const sensor_msgs::LaserScan& scan) {
  return scanGeometryError(static_cast<int>(scan.ranges.size()), scan.angle_min,
                           scan.angle_increment, scan.range_min, scan.range_max);
}

ScanView scanView(const sensor_msgs::LaserScan& scan) {
  return ScanView{scan.ranges.data(), static_cast<int>(scan.ranges.size()), scan.angle_min,
                  scan.angle_increment, scan.range_min, scan.range_max};
}

std::optional<VehicleView> vehicleView(const nav_msgs::Odometry& msg) {
  const geometry_msgs::Point& p = msg.pose.pose.position;
  const geometry_msgs::Vector3& v = msg.twist.twist.linear;
  const geometry_msgs::Quaternion& q = msg.pose.pose.orientation;
  return vehicleFromOdometry(Vector3(p.x, p.y, p.z), Vector3(v.x, v.y, v.z),
                             Quaternion(q.w, q.x, q.y, q.z));
}

EpisodeMessage episodeMessage(const uav_nav_msgs::EpisodeStep& m) {
  EpisodeMessage e;
  e.stamp_ns = stampNs(m.header.stamp);
  e.info.episode_id = m.episode_id;
  e.info.step = m.step;
  e.info.done = m.terminated || m.truncated;
  e.goal_map_m = Eigen::Vector3d(m.goal.x, m.goal.y, m.goal.z);
  StepOutcome& o = e.outcome;
  o.episode_id = m.episode_id;
  o.step = m.step;
  o.reward = static_cast<float>(m.reward);
  o.reward_terms = uav_nav_lcm::rewardTermArray(m.reward_goal, m.reward_collision,
                                                m.reward_stability, m.reward_smoothness,
                                                m.reward_progress);
  o.collided = m.collided;
  o.terminated = m.terminated;
  o.truncated = m.truncated;
  o.reached_goal = m.reached_goal;
  o.out_of_bounds = m.out_of_bounds;
  o.outcome = m.outcome;
  o.layout_id = m.layout_id;
  return e;
}

Eigen::Vector3d transformed(const geometry_msgs::Transform& t, const Eigen::Vector3d& p) {
  const geometry_msgs::Quaternion& q = t.rotation;
  const geometry_msgs::Vector3& d = t.translation;
  return Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized() * p + Eigen::Vector3d(d.x, d.y, d.z);
}

void fillSetpoint(geometry_msgs::TwistStamped& msg, const std::string& frame,
                  const ros::Time& stamp, const Action& setpoint) {
  msg.header.frame_id = frame;
  msg.header.stamp = stamp;
  msg.twist.linear.x = setpoint[0];
  msg.twist.linear.y = setpoint[1];
  msg.twist.linear.z = setpoint[2];
  msg.twist.angular.x = 0.0;  // PX4 ignores roll and pitch rates in velocity mode
  msg.twist.angular.y = 0.0;
  msg.twist.angular.z = setpoint[3];
}

void fillVelocityArrow(visualization_msgs::Marker& msg, const geometry_msgs::TwistStamped& setpoint) {
  msg.header = setpoint.header;
  msg.ns = "cmd_vel";
  msg.id = 0;
  msg.type = visualization_msgs::Marker::ARROW;
  msg.action = visualization_msgs::Marker::ADD;
  msg.pose.orientation.w = 1.0;
  msg.scale.x = 0.05;  // shaft diameter
  msg.scale.y = 0.12;  // head diameter
  msg.scale.z = 0.15;  // head length
  msg.color.r = 0.2f;
  msg.color.g = 0.6f;
  msg.color.b = 1.0f;
  msg.color.a = 1.0f;
  msg.points.resize(2);
  msg.points[0] = geometry_msgs::Point();
  msg.points[1].x = setpoint.twist.linear.x;
  msg.points[1].y = setpoint.twist.linear.y;
  msg.points[1].z = setpoint.twist.linear.z;
}

void appendValues(diagnostic_msgs::DiagnosticStatus& status, const DiagnosticFields& fields) {
  for (const DiagnosticField& f : fields.fields()) {
    diagnostic_msgs::KeyValue kv;
    kv.key = f.key;
    kv.value = f.value;
    status.values.push_back(std::move(kv));
  }
}

uint8_t diagnosticLevel(HealthLevel level) {
  switch (level) {
    case HealthLevel::kError: return diagnostic_msgs::DiagnosticStatus::ERROR;
    case HealthLevel::kWarn: return diagnostic_msgs::DiagnosticStatus::WARN;
    case HealthLevel::kOk: break;
  }
  return diagnostic_msgs::DiagnosticStatus::OK;
}

}  // namespace node
}  // namespace dual_memory_policy

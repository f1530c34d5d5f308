// The policy node's messages as the plain structs of its ROS-free logic, and back.
#pragma once

#include "diagnostic_fields.hpp"
#include "node_logic.hpp"
#include "scan_sync.hpp"

#include "dual_memory_policy/observation.hpp"

#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/time.h>
#include <sensor_msgs/LaserScan.h>
#include <uav_nav_msgs/EpisodeStep.h>
#include <visualization_msgs/Marker.h>

#include <cstdint>
#include <optional>
#include <string>

namespace dual_memory_policy {
namespace node {

inline int64_t stampNs(const ros::Time& t) { return static_cast<int64_t>(t.toNSec()); }
// When a sensor message stamped `stamp` counts as received (ROS time, ns). On sim time the stamp
// is the simulator's clock when it published; our view of /clock (updated on roscpp's own
// thread) can lag behind the messages by several lockstep steps under load, which would look
// like silence. On wall time only the receipt counts: a real sensor's stamps may be skewed.
int64_t receiptNs(const ros::Time& stamp);

// Why the scan cannot be resampled, or "" (scanGeometryError).
std::string scanError(const sensor_msgs::LaserScan& scan);
// A view of the scan's ranges: valid while the message lives.
ScanView scanView(const sensor_msgs::LaserScan& scan);
// nullopt if the pose or twist is not usable (vehicleFromOdometry).
std::optional<VehicleView> vehicleView(const nav_msgs::Odometry& msg);
EpisodeMessage episodeMessage(const uav_nav_msgs::EpisodeStep& msg);
// The point p (in the transform's source frame) in its target frame.
Eigen::Vector3d transformed(const geometry_msgs::Transform& t, const Eigen::Vector3d& p);

// The MAVROS velocity setpoint of DESIGN 4.3 for a setpoint in physical units.
void fillSetpoint(geometry_msgs::TwistStamped& msg, const std::string& frame,
                  const ros::Time& stamp, const Action& setpoint);
// ~viz: the setpoint's linear velocity as an arrow from the vehicle (its frame's origin), 1 m per m/s.
void fillVelocityArrow(visualization_msgs::Marker& msg, const geometry_msgs::TwistStamped& setpoint);
void appendValues(diagnostic_msgs::DiagnosticStatus& status, const DiagnosticFields& fields);
uint8_t diagnosticLevel(HealthLevel level);

}  // namespace node
}  // namespace dual_memory_policy

// The thin conversion of uav_sim's plain marker descriptions (uav_sim/scene_markers.hpp) into
// visualization_msgs; no decisions of its own.
#pragma once

#include "uav_sim/scene_markers.hpp"

#include <ros/time.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

namespace uav_sim {

// Overwrites `out` with `spec` as an ADD marker in frame_id at stamp (lifetime 0: until replaced).
void toMarkerMsg(const MarkerSpec& spec, const std::string& frame_id, const ros::Time& stamp,
                 visualization_msgs::Marker& out);

// `out` becomes the specs in order, reusing its markers' storage; with clear_first a DELETEALL
// marker comes first, so that whatever an earlier array showed on this topic goes away.
void toMarkerArray(const std::vector<MarkerSpec>& specs, const std::string& frame_id, const ros::Time& stamp,
                   bool clear_first, visualization_msgs::MarkerArray& out);

}  // namespace uav_sim

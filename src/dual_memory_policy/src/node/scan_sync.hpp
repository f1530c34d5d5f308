// Matches each scan with the odometry and `episode` message of its stamp (docs/policy_node.md,
// "Matching a scan to its odometry and episode message"). Stamps are ROS stamps in ns. No ROS
// headers: policy_ros.cpp keeps the scan messages and reports their stamps here;
// test/test_scan_sync.cpp checks the rules without a master.
#pragma once

#include "experience_streamer.hpp"
#include "node_logic.hpp"

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace dual_memory_policy {
namespace node {

// One `episode` message (uav_nav_msgs/EpisodeStep), as the node uses it.
struct EpisodeMessage {
  int64_t stamp_ns = 0;
  EpisodeInfo info;
  Eigen::Vector3d goal_map_m = Eigen::Vector3d::Zero();
  StepOutcome outcome;  // position_m unset: the stream takes it from odometry
};

class ScanSync {
 public:
  // episode_required (~stream or ~wait_for_episode): no scan is answered before the first episode message (a
  // streamed step needs its outcome; the simulator republishes the scan until it is answered).
  explicit ScanSync(bool episode_required) : episode_required_(episode_required) {}

  // A valid scan arrived and is now the pending one. True if the scan pending before it had
  // another stamp: its partners never came, so the caller answers it now, before this one, with
  // the newest ones (counted in unsynced()). The same stamp again is the simulator republishing
  // a scan that waits for its partners.
  bool scanArrived(int64_t stamp_ns);
  void odometryArrived(int64_t stamp_ns);
  void episodeArrived(const EpisodeMessage& msg);
  // True, and the scan is no longer pending, if the pending scan may be answered now: odometry
  // has come and, once odometry has been seen with a scan's stamp (the simulator), it and the
  // episode message (if the topic is live) have reached the scan's stamp. Without such stamps
  // (a real vehicle) a scan is answered at once with the latest odometry.
  bool takeReady();

  // The episode message with this stamp, else the newest (the simulator sends none while
  // nothing changes, e.g. after a final step without auto reset); nullptr before the first.
  const EpisodeMessage* episodeFor(int64_t stamp_ns) const;
  // The episode message with exactly this stamp, or nullptr.
  const EpisodeMessage* exactEpisode(int64_t stamp_ns) const;
  uint64_t unsynced() const { return unsynced_; }

 private:
  const std::optional<EpisodeMessage>& ring(size_t age) const;  // age 1 = the newest

  bool episode_required_;
  std::optional<int64_t> pending_, odom_;
  bool stamps_alike_ = false;  // odometry carries the scans' stamps (the simulator)
  bool episodes_seen_ = false;
  std::array<std::optional<EpisodeMessage>, 8> episodes_;
  size_t next_ = 0;
  uint64_t unsynced_ = 0;
};

}  // namespace node
}  // namespace dual_memory_policy

#include "scan_sync.hpp"

namespace dual_memory_policy {
namespace node {

bool ScanSync::scanArrived(int64_t stamp_ns) {
  const bool unsynced = pending_ && *pending_ != stamp_ns;
  if (unsynced) ++unsynced_;
  pending_ = stamp_ns;
  if (odom_ && *odom_ == stamp_ns) stamps_alike_ = true;
  return unsynced;
}

void ScanSync::odometryArrived(int64_t stamp_ns) {
  odom_ = stamp_ns;
  if (pending_ && *pending_ == stamp_ns) stamps_alike_ = true;
}

void ScanSync::episodeArrived(const EpisodeMessage& msg) {
  episodes_seen_ = true;
  episodes_[next_] = msg;
  next_ = (next_ + 1) % episodes_.size();
}

bool ScanSync::takeReady() {
  if (!pending_ || !odom_) return false;
  const int64_t stamp = *pending_;
  // Odometry and episode travel on other connections than the scan, so they may come after it;
  // a newer stamp means ours was missed.
  if (stamps_alike_ && *odom_ < stamp) return false;
  if (episode_required_ && !episodes_seen_) return false;
  if (episodes_seen_ && ring(1)->stamp_ns < stamp) return false;
  pending_.reset();
  return true;
}

const std::optional<EpisodeMessage>& ScanSync::ring(size_t age) const {
  return episodes_[(next_ + episodes_.size() - age) % episodes_.size()];
}

const EpisodeMessage* ScanSync::episodeFor(int64_t stamp_ns) const {
  if (const EpisodeMessage* exact = exactEpisode(stamp_ns)) return exact;
  return ring(1) ? &*ring(1) : nullptr;
}

const EpisodeMessage* ScanSync::exactEpisode(int64_t stamp_ns) const {
  for (size_t age = 1; age <= episodes_.size(); ++age) {  // newest first
    const std::optional<EpisodeMessage>& m = ring(age);
    if (!m) break;
    if (m->stamp_ns == stamp_ns) return &*m;
  }
  return nullptr;
}

}  // namespace node
}  // namespace dual_memory_policy

// The weight file a trainer announced, as both training producers (policy_node ~stream,
// rollout_worker) take it. Header-only: for producers, which link uav_nav_lcm; the core does not.
#pragma once

#include <string>

#include "dual_memory_policy/weight_file.hpp"
#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/hex.hpp"

namespace dual_memory_policy {

// Reads the announced file once (or takes its bytes from info.blob, the pieces a producer with
// `weights_transport: blob` reassembled), checks its SHA-256 against the announce and gives the
// same bytes to every loader check (the reference replay included); the file must hold the announced
// version and, where lstm_dim >= 0 (the run's chunks carry LSTM states of that size), an LSTM
// state of lstm_dim. Throws WeightFileError naming the path and the fault.
inline WeightFile loadAnnouncedWeights(const uav_nav_lcm::AnnounceInfo& info, int lstm_dim) {
  const std::string sha = uav_nav_lcm::toHex(info.sha256.data(), info.sha256.size());
  WeightFile wf = info.blob ? WeightFile::fromAnnouncedBytes(*info.blob, sha, info.version,
                                                             "blob of " + info.path + " (version " +
                                                                 std::to_string(info.version) + ")")
                            : WeightFile::loadAnnounced(info.path, sha, info.version);
  const int file_lstm = wf.config().lstmStateSize();
  if (lstm_dim >= 0 && file_lstm != lstm_dim) {
    throw WeightFileError(info.path + ": LSTM size " + std::to_string(file_lstm) +
                          " differs from the streamed model's " + std::to_string(lstm_dim));
  }
  return wf;
}

}  // namespace dual_memory_policy

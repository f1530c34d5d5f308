// A validated model together with where it came from, as the policy node flies it; ModelSwap
// moves it as one piece; and the ~reload_weights rule. No ROS headers.
#pragma once

#include "experience_streamer.hpp"

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/policy_swap.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "uav_nav_lcm/announce_receiver.hpp"

#include <memory>
#include <optional>
#include <string>

namespace dual_memory_policy {
namespace node {

struct LoadedPolicy {
  LoadedPolicy(const WeightFile& weights, std::string path)
      : policy(weights), path(std::move(path)), sha256_hex(weights.sha256Hex()) {}
  void reset() noexcept { policy.reset(); }
  bool continueFrom(const LoadedPolicy& prev) noexcept { return policy.continueFrom(prev.policy); }

  Policy policy;
  std::string path;
  std::string sha256_hex;
  std::optional<AnnouncedVersion> announced;  // loaded for a trainer's announce (~stream)
};

// Every loader check, the reference replay included. Throws WeightFileError.
std::unique_ptr<LoadedPolicy> loadPolicy(const std::string& path);
// The file of a trainer's announce (loadAnnouncedWeights). *lstm_dim: the LSTM state size of
// the run's chunks, fixed by the first announced model (-1 until then). Throws WeightFileError.
std::unique_ptr<LoadedPolicy> loadAnnounced(const uav_nav_lcm::AnnounceInfo& info, int* lstm_dim);
// "dual/gate, W=126, t_max=600, version 3, sha256 0123456789ab..."
std::string describe(const LoadedPolicy& model);
// "dual/gate", "lstm", ...
std::string variantLabel(const ModelConfig& config);

struct ReloadReply {  // uav_nav_msgs/ReloadWeights' response
  bool success = false;
  uint64_t version = 0;  // of the new file, or of the model still flying
  std::string message;
};
// ~reload_weights: loads and checks the file and offers it to `swap`, or says why not. Streaming
// refuses every file: chunks must carry the version the trainer announced.
ReloadReply reloadWeights(const std::string& path, bool streaming, uint64_t flying_version,
                          ModelSwap<LoadedPolicy>& swap);

}  // namespace node
}  // namespace dual_memory_policy

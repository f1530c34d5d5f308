#include "loaded_policy.hpp"

#include "dual_memory_policy/announced_weights.hpp"

#include <cstdio>

namespace dual_memory_policy {
namespace node {

std::unique_ptr<LoadedPolicy> loadPolicy(const std::string& path) {
  return std::make_unique<LoadedPolicy>(WeightFile::load(path), path);
}

std::unique_ptr<LoadedPolicy> loadAnnounced(const uav_nav_lcm::AnnounceInfo& info, int* lstm_dim) {
  auto model = std::make_unique<LoadedPolicy>(loadAnnouncedWeights(info, *lstm_dim), info.path);
  if (*lstm_dim < 0) *lstm_dim = model->policy.config().lstmStateSize();
  model->announced = AnnouncedVersion{info.session_id, info.version, info.quota};
  return model;
}

std::string describe(const LoadedPolicy& m) {
  const ModelConfig& c = m.policy.config();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s, W=%d, t_max=%d, version %llu, sha256 %.12s...",
                variantLabel(c).c_str(), c.window, c.t_max,
                static_cast<unsigned long long>(c.policy_version), m.sha256_hex.c_str());
  return buf;
}

std::string variantLabel(const ModelConfig& c) {
  return c.variant == Variant::kDual ? std::string("dual/") + fusionName(c.fusion)
                                     : std::string(variantName(c.variant));
}

ReloadReply reloadWeights(const std::string& path, bool streaming, uint64_t flying_version,
                          ModelSwap<LoadedPolicy>& swap) {
  ReloadReply r;
  r.version = flying_version;
  const std::string still_flying = "; still flying version " + std::to_string(flying_version);
  if (streaming) {
    r.message = "refused " + path + ": streaming (~stream), weights follow the trainer's "
                "announces" + still_flying;
    return r;
  }
  try {
    std::unique_ptr<LoadedPolicy> next = loadPolicy(path);
    r.version = next->policy.config().policy_version;
    r.message = "accepted " + describe(*next) +
                "; flying it from the next scan (memory carried over if its layout matches)";
    swap.offer(std::move(next));
    r.success = true;
  } catch (const std::exception& e) {
    r.message = "refused " + path + ": " + e.what() + still_flying;
  }
  return r;
}

}  // namespace node
}  // namespace dual_memory_policy

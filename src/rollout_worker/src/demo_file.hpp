// The demonstration file of docs/imitation.md: one record per recorded step, the observation the
// policy saw, the expert's action for it and the action that was flown, for imitation learning
// (ppo_trainer.imitation reads it). Written by the rollout worker (`--expert=oracle
// --demo_out=FILE`).
//
// Layout: the 8 bytes "UAVDEMO1", a little-endian uint32 n, n bytes of JSON (obs_dim, act_dim,
// obs_version, action_limits, expert, expert_share, seed, record_bytes), then fixed-size records:
//   int64 episode_id, int32 step, int32 layout, int32 movers, float32 obs[obs_dim], float32 expert_u[act_dim],
//   float32 taken_u[act_dim], float32 reward, uint8 flags
// packed without padding; flags bit 0 collided, 1 terminated, 2 truncated, 3 the expert flew the
// step. Actions are normalised (setpoint / limit, in [-1, 1]) as the policy's are.
#pragma once

#include <cstdint>
#include <array>
#include <cstdio>
#include <string>

#include "dual_memory_policy/observation.hpp"
#include "dual_memory_policy/sampler.hpp"

namespace rollout_worker {

struct DemoRecord {
  int64_t episode_id = 0;
  int32_t step = 0;    // index in its episode, from 0
  int32_t layout = 0;
  int32_t movers = 0;  // moving obstacles of the episode's world
  const float* obs = nullptr;  // kObsDim floats
  dual_memory_policy::Action expert_u{};
  dual_memory_policy::Action taken_u{};
  float reward = 0.0f;
  bool collided = false;
  bool terminated = false;
  bool truncated = false;
  bool expert_flew = false;
};

struct DemoFileInfo {
  int obs_version = 0;
  std::array<float, dual_memory_policy::kActDim> action_limits{};
  std::string expert;
  double expert_share = 0.0;
  uint64_t seed = 0;
};

constexpr char kDemoMagic[] = "UAVDEMO1";
// Bytes of one record: ids, observation, two actions, reward, flags.
constexpr size_t kDemoRecordBytes = 8 + 4 + 4 + 4 + 4 * dual_memory_policy::kObsDim + 2 * 4 * dual_memory_policy::kActDim + 4 + 1;

// Writes the header at construction; records are buffered and written by flush() and the
// destructor. Throws std::runtime_error naming the path if it cannot be opened or written.
class DemoFile {
 public:
  DemoFile(const std::string& path, const DemoFileInfo& info);
  ~DemoFile();
  DemoFile(const DemoFile&) = delete;
  DemoFile& operator=(const DemoFile&) = delete;
  void write(const DemoRecord& r);
  void flush();
  int64_t records() const { return records_; }

 private:
  void put(const void* data, size_t bytes);
  std::string path_;
  std::FILE* file_ = nullptr;
  int64_t records_ = 0;
};

}  // namespace rollout_worker

// The policy node's decisions that need no ROS: which scans and odometry are usable, when the
// memory starts afresh, the policy step as the stream records it, tick-latency statistics and
// log throttling. policy_ros.cpp only maps messages onto these; test/test_node_logic.cpp checks
// them without a master. (Matching: scan_sync.hpp; answers: answer_rules.hpp; silence:
// sensor_watch.hpp.)
#pragma once

#include "dual_memory_policy/observation.hpp"
#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/sampler.hpp"
#include "uav_nav_lcm/wall_throttle.hpp"

#include <chrono>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace dual_memory_policy {
namespace node {

// Why a scan cannot be resampled (empty, NaN/Inf angles or limits, angle_increment <= 0), or ""
// if it can. The resampler places beams by angle_min + i * angle_increment, so angle_max is not
// consulted.
std::string scanGeometryError(int count, double angle_min_rad, double angle_increment_rad,
                              double range_min_m, double range_max_m);

// The vehicle state of an odometry message (orientation normalised), or nullopt if its position,
// velocity or orientation is not finite or the quaternion is about zero.
std::optional<VehicleView> vehicleFromOdometry(const Vector3& position_m,
                                               const Vector3& velocity_body_mps,
                                               const Quaternion& orientation);

// What the `episode` topic says about the observation being answered.
struct EpisodeInfo {
  uint32_t episode_id = 0;
  uint32_t step = 0;
  bool done = false;  // terminated or truncated: the next observation belongs to a new episode
};

// Decides when the policy's memory starts afresh: before the first step, at a new episode (its
// id changes, its step is 0, or the previous observation was terminal) and when the memory has
// taken t_max steps (the core does the same inside step(); resetting here first keeps the LSTM
// state recorded "before the step" equal to the state the step really starts from). Without
// episode information (a real vehicle) only the first step and t_max apply.
class EpisodeMemoryRule {
 public:
  explicit EpisodeMemoryRule(int t_max) : t_max_(t_max) {}

  // memory_steps: steps the memory has taken since its last reset (Policy::stepIndex()).
  bool needsReset(const std::optional<EpisodeInfo>& episode, int memory_steps) const;
  // After the step: remembers the episode and counts a gap when the episode advanced by other
  // than one step while the memory ran on (scans the node did not answer). Returns whether the
  // memory started from zero at this step (was_reset, or a memoryReset() since the last step).
  bool stepped(const std::optional<EpisodeInfo>& episode, bool was_reset);
  // The memory was reset for another reason (model swap, non-finite output, sensor silence).
  void memoryReset() { forced_reset_ = true; }
  void setTMax(int t_max) { t_max_ = t_max; }

  uint64_t gaps() const { return gaps_; }
  // Episode step at which the memory last started from zero (rollout_chunk.memory_start).
  uint32_t memoryStartStep() const { return memory_start_step_; }

 private:
  int t_max_;
  bool started_ = false;
  bool forced_reset_ = false;
  std::optional<EpisodeInfo> last_;
  uint32_t memory_start_step_ = 0;
  uint64_t gaps_ = 0;
};

struct LatencySummary {
  size_t samples = 0;            // in the window
  double median_s = 0.0;         // nearest-rank percentiles over the window
  double p99_s = 0.0;
  double max_s = 0.0;
  uint64_t window_overruns = 0;  // samples in the window above the threshold
  uint64_t total_overruns = 0;   // since start
  uint64_t total_samples = 0;
};

// Tick latencies over the last `capacity` ticks. add() is O(1) and allocation-free; summary()
// sorts a copy (meant for a 1 Hz diagnostics timer). One thread.
class LatencyWindow {
 public:
  LatencyWindow(size_t capacity, double overrun_threshold_s);
  void add(double latency_s) noexcept;
  LatencySummary summary();
  double overrunThreshold_s() const { return overrun_threshold_s_; }

 private:
  std::vector<double> ring_, scratch_;
  size_t next_ = 0, size_ = 0;
  double overrun_threshold_s_;
  uint64_t total_samples_ = 0, total_overruns_ = 0;
};

using uav_nav_lcm::WallThrottle;

// One policy step, as the experience stream to the trainer (rollout_chunk over LCM) needs it.
// Sized once per model; filling it allocates nothing.
struct StepRecord {
  int64_t stamp_ns = 0;            // stamp of the scan this step answers
  uint64_t policy_version = 0;
  std::optional<EpisodeInfo> episode;
  bool memory_reset = false;       // the memory started from zero at this step
  uint32_t memory_start_step = 0;  // episode step of the last memory start
  Observation obs{};
  Action u{};                      // sampled (explore) or the mean (deterministic)
  Action mean{};
  Action log_std{};
  float log_prob = 0.0f;           // log N(u; mean, exp(log_std))
  float value = 0.0f;
  float gate_mean = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> lstm_h_before, lstm_c_before;  // empty without an LSTM

  void sizeLstm(int lstm_state_size) {
    lstm_h_before.resize(static_cast<size_t>(lstm_state_size));
    lstm_c_before.resize(static_cast<size_t>(lstm_state_size));
  }
};

// ~seed: the seed itself, or for 0 one drawn from the OS.
uint64_t samplerSeed(uint64_t seed);

// True if every component is finite.
bool allFinite(const Action& a) noexcept;

// Why a `goal` message (geometry_msgs/PoseStamped) is ignored (no frame_id, a non-finite
// position), or "" if it is usable.
std::string goalError(const std::string& frame_id, double x, double y, double z);

// Why an action scale (~action_scale, dynamic_reconfigure) is refused, or "" if it is usable: it
// must be finite and in (0, 1], and exactly 1 with ~stream (the trainer would learn from
// actions that were not flown).
std::string actionScaleError(double scale, bool stream);

// The setpoint published for the policy's: every component (vx, vy, vz, yaw rate) x scale.
Action scaledSetpoint(const Action& setpoint, double scale) noexcept;

// Steps the policy on rec.obs and records the step: the LSTM state before it, mean, log-std,
// value, gate mean, u (sampled if `sampler`, else the mean) and log N(u; mean, sigma). Returns
// whether u, log-std and value are all finite. Stamp, version, episode and memory fields are
// the caller's.
bool stepAndRecord(Policy& policy, GaussianSampler* sampler, StepRecord& rec);

}  // namespace node
}  // namespace dual_memory_policy

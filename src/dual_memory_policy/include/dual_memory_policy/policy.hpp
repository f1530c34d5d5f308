// Streaming, allocation-free inference of the policy family (docs/model.md). PolicyBatch steps N
// independent memories at once (matrix-matrix products, the rollout worker's form); Policy is
// the one-stream form the policy node uses. All buffers are sized at construction; step() and
// reset() allocate nothing (test_policy_allocation.cpp proves it).
//
// The layer headers (linear.hpp, lstm_cell.hpp, ...) are the core's kernels, compiled with its
// flags (CMakeLists.txt); other code uses them only through PolicyBatch / Policy.
//
// Threads: one object belongs to one stepping thread at a time; construction (which copies the
// weights) may run on any thread. Use ModelSwap (policy_swap.hpp) to replace a model live.
#pragma once

#include <Eigen/Core>

#include <array>
#include <limits>
#include <memory>
#include <vector>

#include "dual_memory_policy/attention_layer.hpp"
#include "dual_memory_policy/linear.hpp"
#include "dual_memory_policy/lstm_cell.hpp"
#include "dual_memory_policy/model_config.hpp"
#include "dual_memory_policy/weight_file.hpp"

namespace dual_memory_policy {

struct PolicyOutput {
  std::array<float, kActDim> mean{};     // mean of u (normalised action units)
  std::array<float, kActDim> log_std{};  // clamped to [log_std_min, log_std_max]
  float value = 0.0f;
  float gate_mean = std::numeric_limits<float>::quiet_NaN();  // NaN unless fusion is `gate`
};

class PolicyBatch {
 public:
  // Copies the weights of an accepted file; the WeightFile may be dropped afterwards.
  PolicyBatch(const WeightFile& weights, int num_streams);
  // Out of line on purpose: the buffers are allocated and freed by the core's own Eigen build.
  ~PolicyBatch();
  PolicyBatch(const PolicyBatch&) = delete;
  PolicyBatch& operator=(const PolicyBatch&) = delete;

  const ModelConfig& config() const { return config_; }
  int numStreams() const { return num_streams_; }

  // Fresh memory (LSTM state zero, empty key/value windows, position 0) for all / one stream.
  void reset() noexcept;
  void reset(int stream) noexcept;

  // obs: num_streams * kObsDim floats, stream s at obs + s * kObsDim (raw, un-normalised);
  // out: num_streams outputs. A stream that has taken t_max steps since its reset starts a fresh
  // memory first (the memory horizon, DESIGN 4.5).
  void step(const float* obs, PolicyOutput* out) noexcept;

  // Steps taken since the stream's last reset: the position index (pe row) of its next step.
  int stepIndex(int stream) const { return step_index_[stream]; }
  // LSTM state (h, c) of a stream, e.g. recorded before a rollout chunk; empty without an LSTM.
  Eigen::Ref<const Eigen::VectorXf> lstmHidden(int stream) const;
  Eigen::Ref<const Eigen::VectorXf> lstmCell(int stream) const;

 private:
  void resetStream(int stream) noexcept;
  const Eigen::MatrixXf& headInput() const noexcept;  // h, the buffer the heads read

  ModelConfig config_;
  int num_streams_;
  Eigen::VectorXf obs_mean_, obs_std_;  // (369)
  std::vector<Linear> encoder_;         // 369 -> 256 -> 128, ReLU after each
  LstmCell lstm_;
  Eigen::MatrixXf pe_;  // (d, t_max): column p is pe[p]
  std::vector<StreamingEncoderLayer> layers_;
  Linear proj_lstm_, proj_trans_, fusion_;  // fusion_ is `gate` or `fuse`
  Linear heads_;                            // [actor_mean; critic]: (act + 1, h)
  Eigen::VectorXf log_std_;                 // (act), clamped at construction

  std::vector<int> step_index_, slot_, count_;  // per stream
  Eigen::MatrixXf x_;       // (369, N) normalised observation
  std::vector<Eigen::MatrixXf> enc_;  // (256, N), (128, N): the last is the embedding e_t
  Eigen::MatrixXf trans_;   // (d, N) Transformer stream (e_t + pe, then each layer in place)
  Eigen::MatrixXf cat_;     // (2d, N) [pL; pT]
  Eigen::MatrixXf gate_;    // (d, N) g
  Eigen::MatrixXf fused_;   // (d, N) h of the dual variant
  Eigen::MatrixXf head_out_;  // (act + 1, N)
  Eigen::VectorXf empty_;
};

class Policy {
 public:
  explicit Policy(const WeightFile& weights) : batch_(weights, 1) {}
  const ModelConfig& config() const { return batch_.config(); }
  void reset() noexcept { batch_.reset(); }
  PolicyOutput step(const float* obs) noexcept {
    PolicyOutput out;
    batch_.step(obs, &out);
    return out;
  }
  PolicyOutput step(const std::array<float, kObsDim>& obs) noexcept { return step(obs.data()); }
  int stepIndex() const { return batch_.stepIndex(0); }
  Eigen::Ref<const Eigen::VectorXf> lstmHidden() const { return batch_.lstmHidden(0); }
  Eigen::Ref<const Eigen::VectorXf> lstmCell() const { return batch_.lstmCell(0); }

 private:
  PolicyBatch batch_;
};

// Runs a replay table through a fresh one-stream policy: in is (rows, 1 + kObsDim) row-major,
// column 0 = 1 where an episode starts (reset before that row); out is (rows, kOutputCols):
// mean(4), log_std(4), value, gate_mean. Same layout as the weight file's reference tensors.
void replaySequence(Policy& policy, const float* in, int64_t rows, float* out);

}  // namespace dual_memory_policy

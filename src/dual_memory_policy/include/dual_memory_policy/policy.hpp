// Streaming, allocation-free inference of the policy family (docs/model.md). PolicyBatch steps N
// independent memories at once (matrix-matrix products, the rollout worker's form); Policy is
// the one-stream form the policy node uses. All buffers are sized at construction; step(),
// evaluate(), reset() and continueFrom() allocate nothing (test_policy_allocation.cpp proves it).
//
// Memory of a stream: the LSTM state (h, c), each Transformer layer's key/value ring, the
// position (steps since the memory started) and, with a Transformer, the raw observations of
// its last n_layers*(W-1) steps. Those let a model with other weights take the memory over
// mid-episode (continueFrom, DESIGN 4.5 "Memory across weight swaps").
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

  // Fresh memory (LSTM state zero, empty key/value windows, position 0) for all / one stream.
  void reset() noexcept;
  void reset(int stream) noexcept;

  // obs: num_streams * kObsDim floats, stream s at obs + s * kObsDim (raw, un-normalised);
  // out: num_streams outputs. A stream that has taken t_max steps since its reset starts a fresh
  // memory first (the memory horizon, DESIGN 4.5).
  void step(const float* obs, PolicyOutput* out) noexcept;
  // The outputs step() would give, without advancing any stream's memory (a value pass, e.g.
  // for a bootstrap value before a weight swap): the next step() on the same observation gives
  // the same numbers. A stream at t_max restarts its memory here as step() would.
  void evaluate(const float* obs, PolicyOutput* out) noexcept;

  // Takes over the memory of `prev` (same number of streams, the model of another weight file)
  // for every stream: the LSTM state is copied (the old weights' state, stale as in recurrent
  // PPO), the position and the observation history kept, and every layer's key/value ring
  // rebuilt with these weights from the stream's last min(position, n_layers*(W-1)) raw
  // observations, pe of their positions:
  // exactly the keys/values a full-sequence forward of these weights over those observations
  // gives, which is how the trainer rebuilds a chunk's context (PolicyNet.encode_context). Costs
  // that many encoder + layer evaluations per stream. Returns false, with every stream
  // reset, if prev's memory cannot serve this model (no or another LSTM size, a shorter
  // observation history, another observation version); an MLP takes over any memory of its
  // observation version.
  bool continueFrom(const PolicyBatch& prev) noexcept;

  // Steps taken since the stream's last reset: the position index (pe row) of its next step.
  int stepIndex(int stream) const { return step_index_[stream]; }
  // LSTM state (h, c) of a stream, e.g. recorded before a rollout chunk; empty without an LSTM.
  Eigen::Ref<const Eigen::VectorXf> lstmHidden(int stream) const;
  Eigen::Ref<const Eigen::VectorXf> lstmCell(int stream) const;

 private:
  void resetStream(int stream) noexcept;
  // t_max restarts, then each stream's ring slot and window for the coming step.
  void beginStep() noexcept;
  // The network on obs (LSTM state and rings advance) into out; step_index_ unchanged.
  void compute(const float* obs, PolicyOutput* out) noexcept;
  // Every layer's ring of `stream` from its observation history (continueFrom).
  void rebuildAttention(int stream) noexcept;
  const Eigen::MatrixXf& headInput() const noexcept;  // h, the buffer the heads read

  ModelConfig config_;
  int num_streams_;
  Eigen::VectorXf obs_mean_, obs_std_;  // (obs_dim)
  std::vector<Linear> encoder_;         // obs_dim -> 256 -> 128, ReLU after each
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
  Eigen::MatrixXf saved_h_, saved_c_;  // (H, N): the LSTM state across evaluate()

  // Observation history for continueFrom: C = n_layers*(W-1) with a Transformer, else 0.
  int context_len_ = 0;
  Eigen::MatrixXf history_;  // (obs_dim, N*C): stream s, position p at column s*C + p % C (raw)
  Eigen::MatrixXf ctx_x_;    // (obs_dim, C) rebuild scratch: normalised context observations
  std::vector<Eigen::MatrixXf> ctx_enc_;  // (256, C), (128, C)
  Eigen::MatrixXf ctx_trans_;             // (d, C) the layers' inputs
  ContextScratch ctx_scratch_;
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
  bool continueFrom(const Policy& prev) noexcept { return batch_.continueFrom(prev.batch_); }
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

// The model's hyper-parameters as the weight file's header declares them (docs/weight_format.md).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dual_memory_policy {

constexpr int kObsDim = 371;   // DESIGN 4.2 (observation v3 and v4)
// The observation layout's version; a weight file names the one it was trained on (header
// "obs_version"), the builder encodes the lidar as that version does, and a file of a version
// outside [kOldestObsVersion, kObsVersion] is refused. New files are kObsVersion.
constexpr int kObsVersion = 4;
constexpr int kOldestObsVersion = 3;
constexpr int kActDim = 4;     // DESIGN 4.3: vx, vy, vz, wz
constexpr int kOutputCols = 2 * kActDim + 2;  // replay/reference row: mean, log_std, value, gate

enum class Variant { kMlp, kLstm, kTransformer, kDual };
enum class Fusion { kNone, kGate, kSum, kConcat };

const char* variantName(Variant v);
const char* fusionName(Fusion f);  // "none" for kNone

struct ModelConfig {
  Variant variant = Variant::kDual;
  Fusion fusion = Fusion::kGate;
  int obs_version = kObsVersion;
  int obs_dim = kObsDim;
  int act_dim = kActDim;
  std::vector<int> encoder_sizes{256, 128};  // encoder.{2i}: Linear + ReLU each
  int lstm_hidden = 128;
  int d_model = 128;
  int n_heads = 4;
  int ff_dim = 256;
  int n_layers = 2;
  int window = 64;
  int t_max = 600;
  float layer_norm_eps = 1e-5f;
  float obs_clip = 10.0f;
  float log_std_min = -5.0f;
  float log_std_max = 1.0f;
  std::array<float, kActDim> action_limits{3.0f, 1.0f, 1.0f, 1.0f};
  uint64_t policy_version = 0;
  uint64_t training_step = 0;
  std::string created_by;
  float reference_tolerance = 1e-4f;

  bool hasLstm() const { return variant == Variant::kLstm || variant == Variant::kDual; }
  // Floats in each of the LSTM's h and c (rollout_chunk.lstm_dim); 0 without an LSTM.
  int lstmStateSize() const { return hasLstm() ? lstm_hidden : 0; }
  bool hasTransformer() const {
    return variant == Variant::kTransformer || variant == Variant::kDual;
  }
  bool hasGate() const { return variant == Variant::kDual && fusion == Fusion::kGate; }
  int embeddingSize() const { return encoder_sizes.back(); }
  // Width of h, the vector the actor and critic heads read.
  int headInputSize() const;
};

}  // namespace dual_memory_policy

// Streaming form of torch 1.13 nn.TransformerEncoderLayer (post-norm, ReLU, dropout 0,
// batch_first) for N independent streams: each call adds ONE token per stream and attends over
// that stream's last W tokens, whose keys and values sit in per-stream, per-head ring buffers.
// A past token's keys/values never change (they depend only on earlier layers at that token),
// so this equals the full-sequence forward with the banded causal mask (docs/inference.md).
#pragma once

#include <Eigen/Core>

#include "dual_memory_policy/layer_norm.hpp"
#include "dual_memory_policy/linear.hpp"

namespace dual_memory_policy {

// Torch tensors of one `transformer.layers.{k}` (row-major, as in the weight file).
struct EncoderLayerWeights {
  const float* in_proj_weight = nullptr;   // (3d, d) rows [q; k; v]
  const float* in_proj_bias = nullptr;     // (3d)
  const float* out_proj_weight = nullptr;  // (d, d)
  const float* out_proj_bias = nullptr;    // (d)
  const float* linear1_weight = nullptr;   // (ff, d)
  const float* linear1_bias = nullptr;     // (ff)
  const float* linear2_weight = nullptr;   // (d, ff)
  const float* linear2_bias = nullptr;     // (d)
  const float* norm1_weight = nullptr;     // (d)
  const float* norm1_bias = nullptr;       // (d)
  const float* norm2_weight = nullptr;     // (d)
  const float* norm2_bias = nullptr;       // (d)
};

class StreamingEncoderLayer {
 public:
  StreamingEncoderLayer() = default;
  StreamingEncoderLayer(const EncoderLayerWeights& w, int d_model, int n_heads, int ff_dim,
                        int window, float eps, int num_streams);

  // x (d, N), replaced by the layer's output. Stream s writes its new key/value at ring slot
  // slot[s] and attends over slots [0, count[s]) (count <= W; the ring fills from slot 0 after
  // a reset, so these are exactly the tokens of its window).
  void forwardInPlace(Eigen::Ref<Eigen::MatrixXf> x, const int* slot, const int* count) noexcept;

 private:
  Linear in_proj_, out_proj_, linear1_, linear2_;
  LayerNorm norm1_, norm2_;
  int d_model_ = 0, head_dim_ = 0, n_heads_ = 0, window_ = 0;
  int slots_ = 0;  // W rounded up to a multiple of 8 (the kernel's vector width)
  float scale_ = 1.0f;
  // Per (stream s, head h), block b = s * heads + h:
  //   keys_t_  (hd, slots) row-major at b * hd * slots: key dimension i of every slot together;
  //   values_  (slots, hd) row-major at b * slots * hd: one slot's value together.
  Eigen::VectorXf keys_t_, values_;
  Eigen::MatrixXf qkv_;     // (3d, N) scratch
  Eigen::MatrixXf attn_;    // (d, N) scratch: concatenated heads
  Eigen::MatrixXf proj_;    // (d, N) scratch
  Eigen::MatrixXf ff_;      // (ff, N) scratch
  Eigen::VectorXf scores_;  // (slots) scratch
};

}  // namespace dual_memory_policy

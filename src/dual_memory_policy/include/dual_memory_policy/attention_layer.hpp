// Streaming form of torch 1.13 nn.TransformerEncoderLayer (post-norm, ReLU, dropout 0,
// batch_first) for N independent streams: each call adds ONE token per stream and attends over
// that stream's last W tokens, whose keys and values sit in per-stream, per-head ring buffers.
// A past token's keys/values never change (they depend only on earlier layers at that token),
// so this equals the full-sequence forward with the banded causal mask (docs/inference.md).
// rebuildStream() refills one stream's ring from the layer's inputs at its last steps, for a
// model that takes over a memory mid-episode (PolicyBatch::continueFrom).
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

// Scratch of rebuildStream(), shared by a model's layers; C columns = context steps.
struct ContextScratch {
  Eigen::MatrixXf qkv;   // (3d, C)
  Eigen::MatrixXf attn;  // (d, C)
  Eigen::MatrixXf proj;  // (d, C)
  Eigen::MatrixXf ff;    // (ff, C)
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

  // Full-sequence form over m consecutive steps of one stream, as torch computes a chunk's
  // context (PolicyNet.encode_context): x (d, m) holds the layer's inputs at positions
  // [first, first + m), the last m before the stream's next step; nothing before `first` is
  // attended to. The keys/values of the last min(m, W-1) positions go to their ring slots
  // (position % W), and the layer's outputs at the last n_out positions replace those columns
  // of x (the next layer's inputs). scratch needs m columns.
  void rebuildStream(int stream, Eigen::Ref<Eigen::MatrixXf> x, int first, int n_out,
                     ContextScratch& scratch) noexcept;

 private:
  // Key and value of one token (a column of in_proj's output, rows [q; k; v]) into `slot`.
  void storeKeyValue(Eigen::Index stream, int slot, const float* qkv) noexcept;
  // attn (d) = softmax(q . keys / sqrt(hd)) values per head; keys at key_step floats apart.
  void attendColumns(const float* q, const float* keys, Eigen::Index key_step, int n,
                     float* attn) noexcept;
  // x += attn projected; norm1; x += FFN(x); norm2 (the post-attention half of the layer).
  void finish(Eigen::Ref<Eigen::MatrixXf> x, const Eigen::Ref<const Eigen::MatrixXf>& attn,
              Eigen::Ref<Eigen::MatrixXf> proj, Eigen::Ref<Eigen::MatrixXf> ff) const noexcept;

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

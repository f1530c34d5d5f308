// Streaming form of torch 1.13 nn.TransformerEncoderLayer (post-norm, ReLU, dropout 0,
// batch_first) for N independent streams: each call adds ONE token per stream and attends over
// that stream's last W tokens, whose keys and values sit in per-stream ring buffers. A past
// token's keys/values never change (they depend only on earlier layers at that token), so this
// equals the full-sequence forward with the banded causal mask (docs/inference.md).
#pragma once

#include <Eigen/Core>

#include <cmath>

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
                        int window, float eps, int num_streams)
      : in_proj_(w.in_proj_weight, w.in_proj_bias, 3 * d_model, d_model),
        out_proj_(w.out_proj_weight, w.out_proj_bias, d_model, d_model),
        linear1_(w.linear1_weight, w.linear1_bias, ff_dim, d_model),
        linear2_(w.linear2_weight, w.linear2_bias, d_model, ff_dim),
        norm1_(w.norm1_weight, w.norm1_bias, d_model, eps),
        norm2_(w.norm2_weight, w.norm2_bias, d_model, eps),
        d_model_(d_model),
        head_dim_(d_model / n_heads),
        n_heads_(n_heads),
        window_(window),
        scale_(1.0f / std::sqrt(static_cast<float>(d_model / n_heads))),
        keys_(Eigen::MatrixXf::Zero(d_model, static_cast<Eigen::Index>(window) * num_streams)),
        values_(Eigen::MatrixXf::Zero(d_model, static_cast<Eigen::Index>(window) * num_streams)),
        qkv_(3 * d_model, num_streams),
        attn_(d_model, num_streams),
        proj_(d_model, num_streams),
        ff_(ff_dim, num_streams),
        scores_(window) {}

  // x (d, N), replaced by the layer's output. Stream s writes its new key/value at ring slot
  // slot[s] and attends over slots [0, count[s]) (count <= W; the ring fills from slot 0 after
  // a reset, so these are exactly the tokens of its window).
  void forwardInPlace(Eigen::Ref<Eigen::MatrixXf> x, const int* slot, const int* count) noexcept {
    const Eigen::Index d = d_model_;
    in_proj_.forward(x, qkv_);  // (3d, N)
    for (Eigen::Index s = 0; s < x.cols(); ++s) {
      const Eigen::Index base = s * window_;
      keys_.col(base + slot[s]) = qkv_.col(s).segment(d, d);
      values_.col(base + slot[s]) = qkv_.col(s).segment(2 * d, d);
      const Eigen::Index n = count[s];
      for (Eigen::Index h = 0; h < n_heads_; ++h) {
        const Eigen::Index r = h * head_dim_;
        auto scores = scores_.head(n);
        // (n, hd) x (hd) -> (n): the new query against the window's keys of head h
        scores.noalias() = keys_.block(r, base, head_dim_, n).transpose() *
                           (qkv_.col(s).segment(r, head_dim_) * scale_);
        const float max_score = scores.maxCoeff();
        scores.array() = (scores.array() - max_score).exp();
        scores /= scores.sum();
        // (hd, n) x (n) -> (hd)
        attn_.col(s).segment(r, head_dim_).noalias() =
            values_.block(r, base, head_dim_, n) * scores;
      }
    }
    out_proj_.forward(attn_, proj_);  // (d, N)
    x += proj_;
    norm1_.forwardInPlace(x);
    linear1_.forward(x, ff_);  // (ff, N)
    ff_ = ff_.cwiseMax(0.0f);
    linear2_.forward(ff_, proj_);  // (d, N)
    x += proj_;
    norm2_.forwardInPlace(x);
  }

 private:
  Linear in_proj_, out_proj_, linear1_, linear2_;
  LayerNorm norm1_, norm2_;
  Eigen::Index d_model_ = 0, head_dim_ = 0, n_heads_ = 0, window_ = 0;
  float scale_ = 1.0f;
  Eigen::MatrixXf keys_;    // (d, W*N): stream s owns columns [s*W, (s+1)*W)
  Eigen::MatrixXf values_;  // (d, W*N)
  Eigen::MatrixXf qkv_;     // (3d, N) scratch
  Eigen::MatrixXf attn_;    // (d, N) scratch: concatenated heads
  Eigen::MatrixXf proj_;    // (d, N) scratch
  Eigen::MatrixXf ff_;      // (ff, N) scratch
  Eigen::VectorXf scores_;  // (W) scratch
};

}  // namespace dual_memory_policy

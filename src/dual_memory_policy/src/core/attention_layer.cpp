// StreamingEncoderLayer: projections through Linear's packed kernel, and an AVX2 kernel for one
// query against a head's ring of keys/values (scores over 8 slots per register, no horizontal
// sums; the weighted value sum over 4 independent accumulators).
#include "dual_memory_policy/attention_layer.hpp"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace dual_memory_policy {

namespace {

constexpr int kLanes = 8;

// scores[0, slots) = scale * (q . key of each slot); kt is (hd, slots) row-major, slots % 8 = 0.
// Slots past the filled ones hold stale (finite or not) values that the caller ignores.
void queryScores(const float* q, const float* kt, int hd, int slots, float scale,
                 float* scores) noexcept {
  int j = 0;
  for (; j + 4 * kLanes <= slots; j += 4 * kLanes) {
    __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    for (int i = 0; i < hd; ++i) {
      const __m256 qi = _mm256_set1_ps(q[i] * scale);
      const float* row = kt + static_cast<size_t>(i) * slots + j;
      a0 = _mm256_fmadd_ps(qi, _mm256_loadu_ps(row), a0);
      a1 = _mm256_fmadd_ps(qi, _mm256_loadu_ps(row + 8), a1);
      a2 = _mm256_fmadd_ps(qi, _mm256_loadu_ps(row + 16), a2);
      a3 = _mm256_fmadd_ps(qi, _mm256_loadu_ps(row + 24), a3);
    }
    _mm256_storeu_ps(scores + j, a0);
    _mm256_storeu_ps(scores + j + 8, a1);
    _mm256_storeu_ps(scores + j + 16, a2);
    _mm256_storeu_ps(scores + j + 24, a3);
  }
  for (; j < slots; j += kLanes) {
    __m256 a = _mm256_setzero_ps();
    for (int i = 0; i < hd; ++i) {
      a = _mm256_fmadd_ps(_mm256_set1_ps(q[i] * scale),
                          _mm256_loadu_ps(kt + static_cast<size_t>(i) * slots + j), a);
    }
    _mm256_storeu_ps(scores + j, a);
  }
}

// ctx (hd) = sum_j p[j] * value_j over n slots; v is (slots, hd) row-major.
void weightedValues(const float* p, const float* v, int hd, int n, float* ctx) noexcept {
  int c = 0;
  for (; c + kLanes <= hd; c += kLanes) {
    __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
      const float* vj = v + static_cast<size_t>(j) * hd + c;
      a0 = _mm256_fmadd_ps(_mm256_set1_ps(p[j]), _mm256_loadu_ps(vj), a0);
      a1 = _mm256_fmadd_ps(_mm256_set1_ps(p[j + 1]), _mm256_loadu_ps(vj + hd), a1);
      a2 = _mm256_fmadd_ps(_mm256_set1_ps(p[j + 2]), _mm256_loadu_ps(vj + 2 * hd), a2);
      a3 = _mm256_fmadd_ps(_mm256_set1_ps(p[j + 3]), _mm256_loadu_ps(vj + 3 * hd), a3);
    }
    for (; j < n; ++j) {
      a0 = _mm256_fmadd_ps(_mm256_set1_ps(p[j]),
                           _mm256_loadu_ps(v + static_cast<size_t>(j) * hd + c), a0);
    }
    _mm256_storeu_ps(ctx + c, _mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
  }
  for (; c < hd; ++c) {  // head sizes that are not a multiple of 8
    float sum = 0.0f;
    for (int j = 0; j < n; ++j) sum += p[j] * v[static_cast<size_t>(j) * hd + c];
    ctx[c] = sum;
  }
}

}  // namespace

StreamingEncoderLayer::StreamingEncoderLayer(const EncoderLayerWeights& w, int d_model,
                                             int n_heads, int ff_dim, int window, float eps,
                                             int num_streams)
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
      slots_((window + kLanes - 1) / kLanes * kLanes),
      scale_(1.0f / std::sqrt(static_cast<float>(d_model / n_heads))),
      keys_t_(Eigen::VectorXf::Zero(static_cast<Eigen::Index>(num_streams) * d_model * slots_)),
      values_(Eigen::VectorXf::Zero(static_cast<Eigen::Index>(num_streams) * d_model * slots_)),
      qkv_(3 * d_model, num_streams),
      attn_(d_model, num_streams),
      proj_(d_model, num_streams),
      ff_(ff_dim, num_streams),
      scores_(slots_) {}

void StreamingEncoderLayer::storeKeyValue(Eigen::Index stream, int slot,
                                          const float* qkv) noexcept {
  const int d = d_model_, hd = head_dim_;
  const size_t block = static_cast<size_t>(hd) * slots_;
  for (int h = 0; h < n_heads_; ++h) {
    float* kt = keys_t_.data() + (stream * n_heads_ + h) * block;
    float* vs = values_.data() + (stream * n_heads_ + h) * block;
    for (int i = 0; i < hd; ++i) kt[static_cast<size_t>(i) * slots_ + slot] = qkv[d + h * hd + i];
    std::copy_n(qkv + 2 * d + h * hd, hd, vs + static_cast<size_t>(slot) * hd);
  }
}

void StreamingEncoderLayer::finish(Eigen::Ref<Eigen::MatrixXf> x,
                                   const Eigen::Ref<const Eigen::MatrixXf>& attn,
                                   Eigen::Ref<Eigen::MatrixXf> proj,
                                   Eigen::Ref<Eigen::MatrixXf> ff) const noexcept {
  out_proj_.forward(attn, proj);  // (d, n)
  x += proj;
  norm1_.forwardInPlace(x);
  linear1_.forward(x, ff);  // (ff, n)
  ff = ff.cwiseMax(0.0f);
  linear2_.forward(ff, proj);  // (d, n)
  x += proj;
  norm2_.forwardInPlace(x);
}

void StreamingEncoderLayer::forwardInPlace(Eigen::Ref<Eigen::MatrixXf> x, const int* slot,
                                           const int* count) noexcept {
  const int hd = head_dim_;
  const size_t block = static_cast<size_t>(hd) * slots_;
  in_proj_.forward(x, qkv_);  // (3d, N) = (3d, d) x (d, N)
  for (Eigen::Index s = 0; s < x.cols(); ++s) {
    const float* q = qkv_.col(s).data();
    storeKeyValue(s, slot[s], q);
    const int n = count[s];
    for (int h = 0; h < n_heads_; ++h) {
      const float* kt = keys_t_.data() + (s * n_heads_ + h) * block;
      const float* vs = values_.data() + (s * n_heads_ + h) * block;
      float* scores = scores_.data();
      queryScores(q + h * hd, kt, hd, slots_, scale_, scores);
      auto p = scores_.head(n).array();
      p = (p - p.maxCoeff()).exp();
      p /= p.sum();
      weightedValues(scores, vs, hd, n, attn_.col(s).data() + h * hd);
    }
  }
  finish(x, attn_, proj_, ff_);
}

void StreamingEncoderLayer::attendColumns(const float* q, const float* keys, Eigen::Index key_step,
                                          int n, float* attn) noexcept {
  using Cols = Eigen::Map<const Eigen::MatrixXf, 0, Eigen::OuterStride<>>;
  const int d = d_model_, hd = head_dim_;
  for (int h = 0; h < n_heads_; ++h) {
    const Cols k(keys + d + h * hd, hd, n, Eigen::OuterStride<>(key_step));      // (hd, n)
    const Cols v(keys + 2 * d + h * hd, hd, n, Eigen::OuterStride<>(key_step));  // (hd, n)
    const Eigen::Map<const Eigen::VectorXf> qh(q + h * hd, hd);
    for (int j = 0; j < n; ++j) scores_[j] = scale_ * qh.dot(k.col(j));
    auto p = scores_.head(n).array();
    p = (p - p.maxCoeff()).exp();
    p /= p.sum();
    Eigen::Map<Eigen::VectorXf> out(attn + h * hd, hd);
    out.setZero();
    for (int j = 0; j < n; ++j) out += scores_[j] * v.col(j);
  }
}

void StreamingEncoderLayer::rebuildStream(int stream, Eigen::Ref<Eigen::MatrixXf> x, int first,
                                          int n_out, ContextScratch& scratch) noexcept {
  const int m = static_cast<int>(x.cols());
  auto qkv = scratch.qkv.leftCols(m);
  in_proj_.forward(x, qkv);  // (3d, m): [q; k; v] of every context step
  for (int i = std::max(0, m - (window_ - 1)); i < m; ++i) {
    storeKeyValue(stream, (first + i) % window_, qkv.col(i).data());
  }
  if (n_out <= 0) return;
  // Query j sees the steps max(j - W + 1, 0) .. j of the context (the banded causal mask).
  const Eigen::Index key_step = scratch.qkv.rows();
  for (int c = 0; c < n_out; ++c) {
    const int j = m - n_out + c;
    const int lo = std::max(0, j - window_ + 1);
    attendColumns(qkv.col(j).data(), qkv.col(lo).data(), key_step, j - lo + 1,
                  scratch.attn.col(c).data());
  }
  finish(x.rightCols(n_out), scratch.attn.leftCols(n_out), scratch.proj.leftCols(n_out),
         scratch.ff.leftCols(n_out));
}

}  // namespace dual_memory_policy

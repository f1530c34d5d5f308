// The one matrix kernel of the core: out = W in + b over 16-row weight panels packed at load.
// Register block 16 rows x 4 streams (8 accumulators, enough to hide the FMA latency); a
// 16 x 1 variant with 4-way k unrolling serves the single stream, which is bound by reading
// the weights anyway. Summation order differs from torch only in float32 rounding.
#include "dual_memory_policy/linear.hpp"

#include <immintrin.h>

#include <algorithm>

#if !defined(__AVX2__) || !defined(__FMA__)
#error "dual_memory_policy_core's kernels need AVX2 and FMA (-march=x86-64-v3)"
#endif

namespace dual_memory_policy {

namespace {

constexpr int kRows = Linear::kPanelRows;

// Writes the first `rows` of a 16-row column result.
inline void storeColumn(float* y, __m256 lo, __m256 hi, int rows) noexcept {
  if (rows == kRows) {
    _mm256_storeu_ps(y, lo);
    _mm256_storeu_ps(y + 8, hi);
    return;
  }
  alignas(32) float tmp[kRows];
  _mm256_store_ps(tmp, lo);
  _mm256_store_ps(tmp + 8, hi);
  std::copy_n(tmp, rows, y);
}

// y[c] (16) = bias + sum_k w[k] (16) * x[c][k], for 4 columns c.
inline void panel16x4(const float* w, int k_size, const float* x, Eigen::Index ldx, float* y,
                      Eigen::Index ldy, const float* bias, int rows) noexcept {
  const __m256 b0 = _mm256_load_ps(bias), b1 = _mm256_load_ps(bias + 8);
  __m256 a00 = b0, a01 = b1, a10 = b0, a11 = b1, a20 = b0, a21 = b1, a30 = b0, a31 = b1;
  const float* x0 = x;
  const float* x1 = x + ldx;
  const float* x2 = x + 2 * ldx;
  const float* x3 = x + 3 * ldx;
  for (int k = 0; k < k_size; ++k) {
    const __m256 w0 = _mm256_load_ps(w + kRows * k);
    const __m256 w1 = _mm256_load_ps(w + kRows * k + 8);
    __m256 xb = _mm256_broadcast_ss(x0 + k);
    a00 = _mm256_fmadd_ps(w0, xb, a00);
    a01 = _mm256_fmadd_ps(w1, xb, a01);
    xb = _mm256_broadcast_ss(x1 + k);
    a10 = _mm256_fmadd_ps(w0, xb, a10);
    a11 = _mm256_fmadd_ps(w1, xb, a11);
    xb = _mm256_broadcast_ss(x2 + k);
    a20 = _mm256_fmadd_ps(w0, xb, a20);
    a21 = _mm256_fmadd_ps(w1, xb, a21);
    xb = _mm256_broadcast_ss(x3 + k);
    a30 = _mm256_fmadd_ps(w0, xb, a30);
    a31 = _mm256_fmadd_ps(w1, xb, a31);
  }
  storeColumn(y, a00, a01, rows);
  storeColumn(y + ldy, a10, a11, rows);
  storeColumn(y + 2 * ldy, a20, a21, rows);
  storeColumn(y + 3 * ldy, a30, a31, rows);
}

// One column, k unrolled by 4 into independent accumulators.
inline void panel16x1(const float* w, int k_size, const float* x, float* y, const float* bias,
                      int rows) noexcept {
  __m256 a0 = _mm256_load_ps(bias), a1 = _mm256_load_ps(bias + 8);
  __m256 a2 = _mm256_setzero_ps(), a3 = a2, a4 = a2, a5 = a2, a6 = a2, a7 = a2;
  int k = 0;
  for (; k + 4 <= k_size; k += 4) {
    const float* wk = w + kRows * k;
    __m256 xb = _mm256_broadcast_ss(x + k);
    a0 = _mm256_fmadd_ps(_mm256_load_ps(wk), xb, a0);
    a1 = _mm256_fmadd_ps(_mm256_load_ps(wk + 8), xb, a1);
    xb = _mm256_broadcast_ss(x + k + 1);
    a2 = _mm256_fmadd_ps(_mm256_load_ps(wk + 16), xb, a2);
    a3 = _mm256_fmadd_ps(_mm256_load_ps(wk + 24), xb, a3);
    xb = _mm256_broadcast_ss(x + k + 2);
    a4 = _mm256_fmadd_ps(_mm256_load_ps(wk + 32), xb, a4);
    a5 = _mm256_fmadd_ps(_mm256_load_ps(wk + 40), xb, a5);
    xb = _mm256_broadcast_ss(x + k + 3);
    a6 = _mm256_fmadd_ps(_mm256_load_ps(wk + 48), xb, a6);
    a7 = _mm256_fmadd_ps(_mm256_load_ps(wk + 56), xb, a7);
  }
  for (; k < k_size; ++k) {
    const __m256 xb = _mm256_broadcast_ss(x + k);
    a0 = _mm256_fmadd_ps(_mm256_load_ps(w + kRows * k), xb, a0);
    a1 = _mm256_fmadd_ps(_mm256_load_ps(w + kRows * k + 8), xb, a1);
  }
  const __m256 lo = _mm256_add_ps(_mm256_add_ps(a0, a2), _mm256_add_ps(a4, a6));
  const __m256 hi = _mm256_add_ps(_mm256_add_ps(a1, a3), _mm256_add_ps(a5, a7));
  storeColumn(y, lo, hi, rows);
}

}  // namespace

Linear::Linear(const float* weight, const float* bias, int out_size, int in_size)
    : out_size_(out_size), in_size_(in_size) {
  const int panels = (out_size + kRows - 1) / kRows;
  packed_ = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(panels) * kRows * in_size);
  bias_ = Eigen::VectorXf::Zero(static_cast<Eigen::Index>(panels) * kRows);
  const ConstRowMajorMap w(weight, out_size, in_size);
  for (int row = 0; row < out_size; ++row) {
    const int p = row / kRows, r = row % kRows;
    for (int k = 0; k < in_size; ++k) {
      packed_[(static_cast<Eigen::Index>(p) * in_size + k) * kRows + r] = w(row, k);
    }
    bias_[row] = bias[row];
  }
}

void Linear::forward(const Eigen::Ref<const Eigen::MatrixXf>& in,
                     Eigen::Ref<Eigen::MatrixXf> out) const noexcept {
  eigen_assert(in.rows() == in_size_ && out.rows() == out_size_ && out.cols() == in.cols());
  const Eigen::Index n = in.cols();
  const Eigen::Index ldx = in.outerStride(), ldy = out.outerStride();
  const int panels = static_cast<int>(bias_.size()) / kRows;
  for (int p = 0; p < panels; ++p) {
    const float* w = packed_.data() + static_cast<Eigen::Index>(p) * in_size_ * kRows;
    const float* b = bias_.data() + p * kRows;
    const int rows = std::min(kRows, out_size_ - p * kRows);
    float* y = out.data() + p * kRows;
    Eigen::Index c = 0;
    for (; c + 4 <= n; c += 4) {
      panel16x4(w, in_size_, in.data() + c * ldx, ldx, y + c * ldy, ldy, b, rows);
    }
    for (; c < n; ++c) panel16x1(w, in_size_, in.data() + c * ldx, y + c * ldy, b, rows);
  }
}

}  // namespace dual_memory_policy

// Dense layer in torch nn.Linear layout, applied to a batch of streams (one column per stream).
// The weights are packed once at construction into 16-row panels for an AVX2/FMA kernel
// (linear.cpp), so a step neither repacks nor allocates.
#pragma once

#include <Eigen/Core>

namespace dual_memory_policy {

// Row-major view of a torch tensor (out, in) as it lies in the weight file.
using ConstRowMajorMap =
    Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

class Linear {
 public:
  static constexpr int kPanelRows = 16;  // two 8-float AVX registers

  Linear() = default;
  // weight: (out, in) row-major as torch stores it; bias: (out).
  Linear(const float* weight, const float* bias, int out_size, int in_size);

  // out (out, N) = W (out, in) * in (in, N) + b.
  void forward(const Eigen::Ref<const Eigen::MatrixXf>& in,
               Eigen::Ref<Eigen::MatrixXf> out) const noexcept;

 private:
  int out_size_ = 0;
  int in_size_ = 0;
  // Panel p holds rows [16p, 16p + 16) k-major: packed_[(p * in + k) * 16 + r] = W(16p + r, k),
  // rows past out_size zero.
  Eigen::VectorXf packed_;
  Eigen::VectorXf bias_;  // (panels * 16), zero-padded
};

}  // namespace dual_memory_policy

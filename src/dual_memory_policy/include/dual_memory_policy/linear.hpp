// Dense layer in torch nn.Linear layout, applied to a batch of streams (one column per stream).
// Weights are copied at construction; forward() allocates nothing.
#pragma once

#include <Eigen/Core>

namespace dual_memory_policy {

// Row-major view of a torch tensor (out, in) as it lies in the weight file.
using ConstRowMajorMap =
    Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

class Linear {
 public:
  Linear() = default;
  // weight: (out, in) row-major as torch stores it; bias: (out).
  Linear(const float* weight, const float* bias, int out_size, int in_size)
      : weight_(ConstRowMajorMap(weight, out_size, in_size)),
        bias_(Eigen::Map<const Eigen::VectorXf>(bias, out_size)) {}

  int inSize() const { return static_cast<int>(weight_.cols()); }
  int outSize() const { return static_cast<int>(weight_.rows()); }

  // out (out, N) = W (out, in) * in (in, N) + b; N = 1 falls back to a GEMV inside Eigen.
  void forward(const Eigen::Ref<const Eigen::MatrixXf>& in,
               Eigen::Ref<Eigen::MatrixXf> out) const noexcept {
    out.noalias() = weight_ * in;
    out.colwise() += bias_;
  }

 private:
  Eigen::MatrixXf weight_;  // (out, in), column-major for Eigen's GEMV/GEMM kernels
  Eigen::VectorXf bias_;    // (out)
};

}  // namespace dual_memory_policy

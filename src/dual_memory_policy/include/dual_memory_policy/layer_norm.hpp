// torch nn.LayerNorm over the feature axis (biased variance), in place on a (d, N) batch.
#pragma once

#include <Eigen/Core>

#include <cmath>

namespace dual_memory_policy {

class LayerNorm {
 public:
  LayerNorm() = default;
  LayerNorm(const float* gamma, const float* beta, int size, float eps)
      : gamma_(Eigen::Map<const Eigen::VectorXf>(gamma, size)),
        beta_(Eigen::Map<const Eigen::VectorXf>(beta, size)),
        eps_(eps) {}

  // x (d, N), normalised column by column.
  void forwardInPlace(Eigen::Ref<Eigen::MatrixXf> x) const noexcept {
    const float inv_d = 1.0f / static_cast<float>(x.rows());
    for (Eigen::Index s = 0; s < x.cols(); ++s) {
      auto col = x.col(s);
      const float mean = col.sum() * inv_d;
      col.array() -= mean;
      const float var = col.squaredNorm() * inv_d;
      const float inv_std = 1.0f / std::sqrt(var + eps_);
      col.array() = col.array() * inv_std * gamma_.array() + beta_.array();
    }
  }

 private:
  Eigen::VectorXf gamma_;  // (d)
  Eigen::VectorXf beta_;   // (d)
  float eps_ = 1e-5f;
};

}  // namespace dual_memory_policy

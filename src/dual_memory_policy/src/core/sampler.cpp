#include "dual_memory_policy/sampler.hpp"

#include <algorithm>
#include <cmath>

namespace dual_memory_policy {

float gaussianLogProb(const Action& u, const Action& mean, const Action& log_std) noexcept {
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  double sum = 0.0;
  for (int i = 0; i < kActDim; ++i) {
    const double z = (static_cast<double>(u[i]) - mean[i]) / std::exp(static_cast<double>(log_std[i]));
    sum += -0.5 * z * z - log_std[i] - half_log_2pi;
  }
  return static_cast<float>(sum);
}

Action actionToSetpoint(const Action& u, const std::array<float, kActDim>& limits) noexcept {
  Action out;
  for (int i = 0; i < kActDim; ++i) out[i] = std::clamp(u[i], -1.0f, 1.0f) * limits[i];
  return out;
}

Action GaussianSampler::sample(const Action& mean, const Action& log_std) noexcept {
  Action u;
  for (int i = 0; i < kActDim; ++i) {
    u[i] = static_cast<float>(mean[i] + std::exp(static_cast<double>(log_std[i])) * normal_(rng_));
  }
  return u;
}

}  // namespace dual_memory_policy

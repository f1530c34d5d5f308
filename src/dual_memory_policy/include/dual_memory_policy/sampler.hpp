// The policy's action distribution (DESIGN 4.3): a seeded diagonal Gaussian over u, its
// log-probability as torch.distributions.Normal(mean, exp(log_std)).log_prob(u).sum(-1), and the
// setpoint clip(u, -1, 1) * action_limits.
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "dual_memory_policy/model_config.hpp"
#include "dual_memory_policy/policy.hpp"

namespace dual_memory_policy {

using Action = std::array<float, kActDim>;

// sum_i -0.5 ((u_i - mean_i) / exp(log_std_i))^2 - log_std_i - 0.5 log(2 pi), in double.
float gaussianLogProb(const Action& u, const Action& mean, const Action& log_std) noexcept;

// clip(u, -1, 1) * limits: what the vehicle receives (vx, vy, vz in m/s, wz in rad/s).
Action actionToSetpoint(const Action& u, const std::array<float, kActDim>& limits) noexcept;

// Not thread-safe: one sampler per producing thread.
class GaussianSampler {
 public:
  explicit GaussianSampler(uint64_t seed) : rng_(seed) {}
  // u = mean + exp(log_std) * z, z ~ N(0, I).
  Action sample(const Action& mean, const Action& log_std) noexcept;
  Action sample(const PolicyOutput& out) noexcept { return sample(out.mean, out.log_std); }

 private:
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace dual_memory_policy

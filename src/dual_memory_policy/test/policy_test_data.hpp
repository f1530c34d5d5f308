// Inputs and comparisons shared by the core's policy tests (parity, continue, swap, allocation).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"

namespace dual_memory_policy {
namespace test {

// A reference weight file of the build (DMP_TEST_DATA_DIR), e.g. "dual_gate".
inline std::string dataFile(const std::string& model) {
  return std::string(DMP_TEST_DATA_DIR) + "/" + model + ".uavw";
}

// `rows` raw observations, back to back, uniform in [0, 1].
inline std::vector<float> uniformObservations(int rows, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::vector<float> obs(static_cast<size_t>(rows) * kObsDim);
  for (float& v : obs) v = unit(rng);
  return obs;
}

// `rows` raw observations shaped like DESIGN 4.2 (ranges in [0, 1], small other terms).
inline std::vector<float> shapedObservations(int rows, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  std::normal_distribution<float> normal(0.0f, 0.5f);
  std::vector<float> obs;
  obs.reserve(static_cast<size_t>(rows) * kObsDim);
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < kObsDim; ++i) obs.push_back(i < 360 ? unit(rng) : normal(rng));
  }
  return obs;
}

// Largest difference of mean, log_std, value and gate; infinite if only one gate is NaN.
inline float maxAbsDiff(const PolicyOutput& a, const PolicyOutput& b) {
  float m = std::fabs(a.value - b.value);
  for (int i = 0; i < kActDim; ++i) {
    m = std::max(m, std::fabs(a.mean[i] - b.mean[i]));
    m = std::max(m, std::fabs(a.log_std[i] - b.log_std[i]));
  }
  if (std::isnan(a.gate_mean) != std::isnan(b.gate_mean)) return INFINITY;
  if (!std::isnan(a.gate_mean)) m = std::max(m, std::fabs(a.gate_mean - b.gate_mean));
  return m;
}

}  // namespace test
}  // namespace dual_memory_policy

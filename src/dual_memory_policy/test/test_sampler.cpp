// The action distribution: log-probabilities against torch.distributions.Normal, the seeded
// sampler's statistics, and the clipped, scaled setpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "dual_memory_policy/sampler.hpp"

namespace dmp = dual_memory_policy;

namespace {

struct Case {
  dmp::Action mean, log_std, u;
  double log_prob;
};

std::vector<Case> torchCases() {
  std::ifstream in(std::string(DMP_TEST_DATA_DIR) + "/torch_logprob_cases.txt");
  std::vector<Case> cases;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    Case c;
    for (float& v : c.mean) s >> v;
    for (float& v : c.log_std) s >> v;
    for (float& v : c.u) s >> v;
    s >> c.log_prob;
    if (s) cases.push_back(c);
  }
  return cases;
}

TEST(Sampler, test_log_prob_matches_torch_normal_log_prob) {
  const std::vector<Case> cases = torchCases();
  ASSERT_EQ(cases.size(), 64u);
  for (const Case& c : cases) {
    const double lp = dmp::gaussianLogProb(c.u, c.mean, c.log_std);
    // torch works in float32; tails reach |log_prob| ~ 1e2, so allow float32 rounding of that.
    EXPECT_NEAR(lp, c.log_prob, 1e-4 + 2e-6 * std::fabs(c.log_prob));
  }
}

TEST(Sampler, test_log_prob_of_the_mean_is_the_normalising_constant) {
  const dmp::Action mean{0.1f, -0.2f, 0.3f, 0.0f};
  const dmp::Action log_std{0.0f, 0.0f, 0.0f, 0.0f};
  EXPECT_NEAR(dmp::gaussianLogProb(mean, mean, log_std), -2.0 * std::log(2.0 * M_PI), 1e-6);
  const dmp::Action log_std_half{-1.0f, -1.0f, -1.0f, -1.0f};
  EXPECT_NEAR(dmp::gaussianLogProb(mean, mean, log_std_half), 4.0 - 2.0 * std::log(2.0 * M_PI),
              1e-6);
}

TEST(Sampler, test_same_seed_gives_same_samples_and_other_seed_differs) {
  dmp::GaussianSampler a(42), b(42), c(43);
  const dmp::Action mean{0.0f, 0.5f, -0.5f, 0.0f};
  const dmp::Action log_std{-1.0f, -0.5f, 0.0f, 0.5f};
  for (int k = 0; k < 10; ++k) {
    const dmp::Action ua = a.sample(mean, log_std), ub = b.sample(mean, log_std);
    const dmp::Action uc = c.sample(mean, log_std);
    EXPECT_EQ(ua, ub);
    EXPECT_NE(ua, uc);
  }
}

TEST(Sampler, test_sample_moments_match_mean_and_std) {
  dmp::GaussianSampler sampler(7);
  const dmp::Action mean{0.3f, -0.7f, 0.0f, 1.5f};
  const dmp::Action log_std{-2.0f, -0.5f, 0.0f, 1.0f};
  constexpr int kDraws = 200000;
  std::array<double, dmp::kActDim> sum{}, sum_sq{};
  double lp_sum = 0.0;
  for (int k = 0; k < kDraws; ++k) {
    const dmp::Action u = sampler.sample(mean, log_std);
    for (int i = 0; i < dmp::kActDim; ++i) {
      sum[i] += u[i];
      sum_sq[i] += static_cast<double>(u[i]) * u[i];
    }
    lp_sum += dmp::gaussianLogProb(u, mean, log_std);
  }
  double entropy = 0.0;
  for (int i = 0; i < dmp::kActDim; ++i) {
    const double m = sum[i] / kDraws;
    const double sd = std::sqrt(sum_sq[i] / kDraws - m * m);
    const double sigma = std::exp(static_cast<double>(log_std[i]));
    EXPECT_NEAR(m, mean[i], 5.0 * sigma / std::sqrt(kDraws)) << "dim " << i;
    EXPECT_NEAR(sd, sigma, 0.01 * sigma) << "dim " << i;
    entropy += 0.5 + 0.5 * std::log(2.0 * M_PI) + log_std[i];
  }
  // E[-log p(u)] is the entropy of the distribution.
  EXPECT_NEAR(-lp_sum / kDraws, entropy, 0.02);
}

TEST(Sampler, test_setpoint_is_clipped_then_scaled_by_limits) {
  const std::array<float, dmp::kActDim> limits{3.0f, 1.0f, 1.0f, 1.0f};
  const dmp::Action sp = dmp::actionToSetpoint({0.5f, -2.0f, 1.5f, -0.25f}, limits);
  EXPECT_FLOAT_EQ(sp[0], 1.5f);
  EXPECT_FLOAT_EQ(sp[1], -1.0f);
  EXPECT_FLOAT_EQ(sp[2], 1.0f);
  EXPECT_FLOAT_EQ(sp[3], -0.25f);
}

}  // namespace

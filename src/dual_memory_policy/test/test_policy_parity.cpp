// C++ streaming inference against the torch exporter's reference outputs, for every variant
// and fusion, and the batched form against the one-stream form.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "policy_test_data.hpp"

namespace dmp = dual_memory_policy;

namespace {

using dmp::test::dataFile;
using dmp::test::maxAbsDiff;
using dmp::test::shapedObservations;

class ParityTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ParityTest, test_streaming_outputs_match_torch_reference_within_1e4) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  const dmp::Tensor& in = file.tensor(dmp::kReferenceInputs);
  const dmp::Tensor& want = file.tensor(dmp::kReferenceOutputs);
  const int64_t rows = in.shape[0];
  ASSERT_EQ(rows, 2 * file.config().window + 40);
  dmp::Policy policy(file);
  std::vector<float> got(static_cast<size_t>(rows) * dmp::kOutputCols);
  dmp::replaySequence(policy, in.data.data(), rows, got.data());
  float max_diff = 0.0f;
  for (int64_t r = 0; r < rows; ++r) {
    for (int c = 0; c < dmp::kOutputCols; ++c) {
      const float g = got[r * dmp::kOutputCols + c], w = want.data[r * dmp::kOutputCols + c];
      if (c == dmp::kOutputCols - 1 && !file.config().hasGate()) {
        EXPECT_TRUE(std::isnan(g) && std::isnan(w)) << "row " << r;
        continue;
      }
      ASSERT_FALSE(std::isnan(g)) << "row " << r << " col " << c;
      EXPECT_NEAR(g, w, 1e-4f) << "row " << r << " col " << c;
      max_diff = std::max(max_diff, std::fabs(g - w));
    }
  }
  RecordProperty("max_abs_diff", std::to_string(max_diff));
  EXPECT_LE(file.referenceMaxAbsDiff(), 1e-4f);
}

TEST_P(ParityTest, test_memory_changes_outputs_only_for_memory_variants) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  const std::vector<float> obs = shapedObservations(2, 5);
  dmp::Policy policy(file);
  policy.step(obs.data());
  const dmp::PolicyOutput second_with_history = policy.step(obs.data() + dmp::kObsDim);
  policy.reset();
  const dmp::PolicyOutput second_fresh = policy.step(obs.data() + dmp::kObsDim);
  if (file.config().variant == dmp::Variant::kMlp) {
    EXPECT_EQ(maxAbsDiff(second_with_history, second_fresh), 0.0f);
  } else {
    EXPECT_GT(maxAbsDiff(second_with_history, second_fresh), 1e-5f);
  }
}

TEST_P(ParityTest, test_batched_streams_equal_independent_single_streams) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  constexpr int kStreams = 16;
  const int steps = 2 * file.config().window + 20;
  dmp::PolicyBatch batch(file, kStreams);
  std::vector<std::unique_ptr<dmp::Policy>> singles;
  for (int s = 0; s < kStreams; ++s) singles.push_back(std::make_unique<dmp::Policy>(file));
  const std::vector<float> obs = shapedObservations(steps * kStreams, 9);
  std::vector<dmp::PolicyOutput> out(kStreams);
  float max_diff = 0.0f;
  for (int t = 0; t < steps; ++t) {
    // Stream s restarts its episode every 40 + 3 s steps: positions differ across the batch.
    for (int s = 0; s < kStreams; ++s) {
      if (t > 0 && t % (40 + 3 * s) == 0) {
        batch.reset(s);
        singles[s]->reset();
      }
    }
    batch.step(obs.data() + static_cast<size_t>(t) * kStreams * dmp::kObsDim, out.data());
    for (int s = 0; s < kStreams; ++s) {
      const float* o = obs.data() + (static_cast<size_t>(t) * kStreams + s) * dmp::kObsDim;
      const dmp::PolicyOutput single = singles[s]->step(o);
      max_diff = std::max(max_diff, maxAbsDiff(out[s], single));
      ASSERT_EQ(batch.stepIndex(s), singles[s]->stepIndex());
    }
  }
  EXPECT_LE(max_diff, 1e-5f);
}

TEST_P(ParityTest, test_memory_resets_itself_after_t_max_steps) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  const int t_max = file.config().t_max;
  const std::vector<float> obs = shapedObservations(t_max + 2, 3);
  dmp::Policy long_run(file);
  for (int t = 0; t < t_max; ++t) long_run.step(obs.data() + t * dmp::kObsDim);
  EXPECT_EQ(long_run.stepIndex(), t_max);
  dmp::Policy fresh(file);
  for (int k = 0; k < 2; ++k) {
    const float* o = obs.data() + (t_max + k) * dmp::kObsDim;
    const dmp::PolicyOutput after_horizon = long_run.step(o);
    const dmp::PolicyOutput first_steps = fresh.step(o);
    EXPECT_EQ(maxAbsDiff(after_horizon, first_steps), 0.0f) << "step " << k << " after t_max";
  }
  EXPECT_EQ(long_run.stepIndex(), 2);
}

TEST_P(ParityTest, test_log_std_is_clamped_and_gate_reported_only_with_gate) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  const dmp::ModelConfig& c = file.config();
  const float* raw = file.data("actor_logstd");
  dmp::Policy policy(file);
  const std::vector<float> obs = shapedObservations(1, 1);
  const dmp::PolicyOutput out = policy.step(obs.data());
  for (int i = 0; i < dmp::kActDim; ++i) {
    EXPECT_EQ(out.log_std[i], std::min(std::max(raw[i], c.log_std_min), c.log_std_max));
  }
  // The exporter sets one raw log-std under the minimum and one over the maximum.
  EXPECT_EQ(out.log_std[2], c.log_std_min);
  EXPECT_EQ(out.log_std[3], c.log_std_max);
  if (c.hasGate()) {
    EXPECT_GT(out.gate_mean, 0.0f);
    EXPECT_LT(out.gate_mean, 1.0f);
  } else {
    EXPECT_TRUE(std::isnan(out.gate_mean));
  }
}

TEST_P(ParityTest, test_lstm_state_is_exposed_for_memory_variants_and_zero_after_reset) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile(GetParam()));
  dmp::Policy policy(file);
  const std::vector<float> obs = shapedObservations(1, 2);
  policy.step(obs.data());
  if (!file.config().hasLstm()) {
    EXPECT_EQ(policy.lstmHidden().size(), 0);
    return;
  }
  ASSERT_EQ(policy.lstmHidden().size(), file.config().lstm_hidden);
  EXPECT_GT(policy.lstmHidden().norm(), 0.0f);
  EXPECT_GT(policy.lstmCell().norm(), 0.0f);
  policy.reset();
  EXPECT_EQ(policy.lstmHidden().norm(), 0.0f);
  EXPECT_EQ(policy.lstmCell().norm(), 0.0f);
}

INSTANTIATE_TEST_SUITE_P(AllVariants, ParityTest,
                         ::testing::Values("mlp", "lstm", "transformer", "dual_gate", "dual_sum",
                                           "dual_concat"));

TEST(ParityConfig, test_header_values_reach_the_config) {
  const dmp::WeightFile file = dmp::WeightFile::load(dataFile("dual_gate"));
  const dmp::ModelConfig& c = file.config();
  EXPECT_EQ(c.variant, dmp::Variant::kDual);
  EXPECT_EQ(c.fusion, dmp::Fusion::kGate);
  EXPECT_EQ(c.window, 64);
  EXPECT_EQ(c.t_max, 600);
  EXPECT_EQ(c.encoder_sizes, (std::vector<int>{256, 128}));
  EXPECT_FLOAT_EQ(c.action_limits[0], 3.0f);
  EXPECT_FLOAT_EQ(c.reference_tolerance, 1e-4f);
  EXPECT_EQ(file.sha256Hex().size(), 64u);
}

}  // namespace

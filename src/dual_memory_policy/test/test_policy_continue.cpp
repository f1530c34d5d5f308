// Memory across weight swaps (DESIGN 4.5): a model that takes over another's memory mid-episode
// (continueFrom) keeps the LSTM state and rebuilds the attention rings from the last
// n_layers*(W-1) observations, giving what the trainer computes for a chunk that starts at the
// swap (torch reference from torch_swap_cases.py); evaluate() leaves the memory untouched.
#include <gtest/gtest.h>

#include <xtensor/xarray.hpp>
#include <xtensor/xnpy.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "policy_test_data.hpp"

namespace dmp = dual_memory_policy;

namespace {

using dmp::test::maxAbsDiff;
using dmp::test::shapedObservations;

std::string dataPath(const std::string& name) { return std::string(DMP_TEST_DATA_DIR) + "/" + name; }

dmp::WeightFile load(const std::string& model) { return dmp::WeightFile::load(dataPath(model + ".uavw")); }

class ContinueTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ContinueTest, test_swaps_mid_episode_match_the_trainers_chunk_replay_within_1e4) {
  const std::string model = GetParam();
  const xt::xarray<float> in = xt::load_npy<float>(dataPath("swap_" + model + "_in.npy"));
  const xt::xarray<float> want = xt::load_npy<float>(dataPath("swap_" + model + "_out.npy"));
  const int rows = static_cast<int>(in.shape()[0]);
  ASSERT_EQ(in.shape()[1], static_cast<size_t>(2 + dmp::kObsDim));
  ASSERT_EQ(want.shape()[0], in.shape()[0]);
  dmp::Policy a(load(model)), b(load(model + "_seed8"));
  dmp::Policy* policies[2] = {&a, &b};
  ASSERT_EQ(in(0, 0), 1.0f);
  int active = 0, swaps = 0;
  float max_diff = 0.0f, max_diff_after_300 = 0.0f;  // rows from the swap at 330 on
  for (int r = 0; r < rows; ++r) {
    const int file = static_cast<int>(in(r, 1));
    if (file != active) {
      const int step = policies[active]->stepIndex();
      ASSERT_TRUE(policies[file]->continueFrom(*policies[active])) << "row " << r;
      EXPECT_EQ(policies[file]->stepIndex(), step);  // positions stay episode steps
      const auto h_old = policies[active]->lstmHidden();
      const auto h_new = policies[file]->lstmHidden();
      ASSERT_EQ(h_old.size(), h_new.size());
      for (Eigen::Index i = 0; i < h_new.size(); ++i) EXPECT_EQ(h_new[i], h_old[i]);  // kept as is
      active = file;
      ++swaps;
    }
    const dmp::PolicyOutput o = policies[active]->step(&in(r, 2));
    const float got[dmp::kOutputCols] = {o.mean[0], o.mean[1], o.mean[2], o.mean[3],
                                         o.log_std[0], o.log_std[1], o.log_std[2], o.log_std[3],
                                         o.value, o.gate_mean};
    for (int c = 0; c < dmp::kOutputCols; ++c) {
      const float w = want(r, c);
      if (std::isnan(w)) {
        EXPECT_TRUE(std::isnan(got[c])) << "row " << r << " col " << c;
        continue;
      }
      const float d = std::fabs(got[c] - w);
      EXPECT_LE(d, 1e-4f) << "row " << r << " col " << c << ": " << got[c] << " vs torch " << w;
      max_diff = std::max(max_diff, d);
      if (r >= 330) max_diff_after_300 = std::max(max_diff_after_300, d);
    }
  }
  EXPECT_EQ(swaps, 3);
  RecordProperty("max_abs_diff", std::to_string(max_diff));
  RecordProperty("max_abs_diff_from_step_330", std::to_string(max_diff_after_300));
}

// The same rows with the memory reset at each swap instead differ from the trainer's replay
// (for the memory variants): the comparison above can fail.
TEST_P(ContinueTest, test_a_reset_at_the_swap_would_not_match_the_trainer) {
  const std::string model = GetParam();
  if (model == "mlp") GTEST_SKIP() << "no memory";
  const xt::xarray<float> in = xt::load_npy<float>(dataPath("swap_" + model + "_in.npy"));
  const xt::xarray<float> want = xt::load_npy<float>(dataPath("swap_" + model + "_out.npy"));
  dmp::Policy a(load(model)), b(load(model + "_seed8"));
  dmp::Policy* policies[2] = {&a, &b};
  int active = 0;
  float max_diff = 0.0f;
  for (int r = 0; r < static_cast<int>(in.shape()[0]); ++r) {
    const int file = static_cast<int>(in(r, 1));
    if (file != active) {
      policies[file]->reset();
      active = file;
    }
    const dmp::PolicyOutput o = policies[active]->step(&in(r, 2));
    if (r >= 330) max_diff = std::max(max_diff, std::fabs(o.value - want(r, 8)));
  }
  EXPECT_GT(max_diff, 1e-3f);
}

TEST_P(ContinueTest, test_batched_continue_equals_independent_single_streams) {
  const dmp::WeightFile old_file = load(GetParam());
  const dmp::WeightFile new_file = load(GetParam() + "_seed8");
  // Stream s has taken lengths[s] steps at the swap: none, fewer than W, fewer than 126, more.
  const std::vector<int> lengths = {0, 1, 40, 100, 126, 127, 350, 599};
  const int n = static_cast<int>(lengths.size());
  const int after = 30;
  const int total = 600 + after;
  const std::vector<float> obs = shapedObservations(total * n, 21);
  auto row = [&](int t, int s) { return obs.data() + (static_cast<size_t>(t) * n + s) * dmp::kObsDim; };

  dmp::PolicyBatch old_batch(old_file, n);
  std::vector<std::unique_ptr<dmp::Policy>> old_singles;
  for (int s = 0; s < n; ++s) old_singles.push_back(std::make_unique<dmp::Policy>(old_file));
  std::vector<dmp::PolicyOutput> out(n);
  std::vector<float> step_obs(static_cast<size_t>(n) * dmp::kObsDim);
  // Stream s starts its episode at 599 - lengths[s] (a reset there) so that all swap at once.
  for (int t = 0; t < 599; ++t) {
    for (int s = 0; s < n; ++s) {
      if (t == 599 - lengths[s]) {
        old_batch.reset(s);
        old_singles[s]->reset();
      }
      std::copy_n(row(t, s), dmp::kObsDim, step_obs.data() + static_cast<size_t>(s) * dmp::kObsDim);
      if (t >= 599 - lengths[s]) old_singles[s]->step(row(t, s));
    }
    old_batch.step(step_obs.data(), out.data());
  }
  for (int s = 0; s < n; ++s) {
    if (lengths[s] == 0) old_batch.reset(s);  // its episode starts at the swap
  }
  dmp::PolicyBatch new_batch(new_file, n);
  ASSERT_TRUE(new_batch.continueFrom(old_batch));
  std::vector<std::unique_ptr<dmp::Policy>> new_singles;
  for (int s = 0; s < n; ++s) {
    new_singles.push_back(std::make_unique<dmp::Policy>(new_file));
    ASSERT_TRUE(new_singles[s]->continueFrom(*old_singles[s]));
    ASSERT_EQ(new_batch.stepIndex(s), lengths[s]);
    ASSERT_EQ(new_singles[s]->stepIndex(), lengths[s]);
  }
  float max_diff = 0.0f;
  for (int t = 599; t < 599 + after; ++t) {
    for (int s = 0; s < n; ++s) {
      std::copy_n(row(t, s), dmp::kObsDim, step_obs.data() + static_cast<size_t>(s) * dmp::kObsDim);
    }
    new_batch.step(step_obs.data(), out.data());
    for (int s = 0; s < n; ++s) max_diff = std::max(max_diff, maxAbsDiff(out[s], new_singles[s]->step(row(t, s))));
  }
  EXPECT_LE(max_diff, 1e-5f);
}

TEST_P(ContinueTest, test_swap_to_the_same_weights_changes_no_output) {
  const dmp::WeightFile file = load(GetParam());
  const std::vector<float> obs = shapedObservations(420, 8);
  for (int swap_at : {10, 90, 333}) {
    dmp::Policy run(file), swapped(file), next(file);
    float max_diff = 0.0f;
    dmp::Policy* current = &swapped;
    for (int t = 0; t < 420; ++t) {
      if (t == swap_at) {
        ASSERT_TRUE(next.continueFrom(swapped));
        current = &next;
      }
      const float* o = obs.data() + static_cast<size_t>(t) * dmp::kObsDim;
      max_diff = std::max(max_diff, maxAbsDiff(run.step(o), current->step(o)));
    }
    EXPECT_LE(max_diff, 1e-5f) << "swap at step " << swap_at;
  }
}

TEST_P(ContinueTest, test_evaluate_gives_the_step_outputs_and_leaves_the_memory) {
  const dmp::WeightFile file = load(GetParam());
  const int t_max = file.config().t_max;
  const std::vector<float> obs = shapedObservations(t_max + 20, 6);
  dmp::Policy plain(file);
  dmp::PolicyBatch probed(file, 1);
  for (int t = 0; t < t_max + 20; ++t) {
    const float* o = obs.data() + static_cast<size_t>(t) * dmp::kObsDim;
    dmp::PolicyOutput peek, stepped;
    if (t % 7 == 3 || t == t_max) {  // t_max: evaluate restarts the memory as step would
      probed.evaluate(o, &peek);
      probed.evaluate(o, &peek);
    }
    probed.step(o, &stepped);
    const dmp::PolicyOutput want = plain.step(o);
    ASSERT_EQ(maxAbsDiff(stepped, want), 0.0f) << "step " << t;
    if (t % 7 == 3 || t == t_max) {
      EXPECT_EQ(maxAbsDiff(peek, want), 0.0f) << "step " << t;
    }
    ASSERT_EQ(probed.stepIndex(0), plain.stepIndex());
  }
}

INSTANTIATE_TEST_SUITE_P(AllVariants, ContinueTest,
                         ::testing::Values("mlp", "lstm", "transformer", "dual_gate", "dual_sum",
                                           "dual_concat"));

TEST(ContinueLayouts, test_a_memory_that_cannot_serve_the_model_starts_fresh) {
  const std::vector<float> obs = shapedObservations(200, 3);
  struct Case {
    std::string from, to;
    bool kept;
  };
  for (const Case& k : {Case{"lstm", "dual_gate", false}, Case{"transformer", "dual_gate", false},
                        Case{"transformer", "lstm", false}, Case{"dual_gate", "lstm", true},
                        Case{"dual_gate", "transformer", true}, Case{"lstm", "mlp", true}}) {
    dmp::Policy from(load(k.from)), to(load(k.to + "_seed8")), fresh(load(k.to + "_seed8"));
    for (int t = 0; t < 150; ++t) from.step(obs.data() + static_cast<size_t>(t) * dmp::kObsDim);
    EXPECT_EQ(to.continueFrom(from), k.kept) << k.from << " -> " << k.to;
    EXPECT_EQ(to.stepIndex(), k.kept ? 150 : 0) << k.from << " -> " << k.to;
    if (!k.kept) {
      const float* o = obs.data() + 150 * dmp::kObsDim;
      EXPECT_EQ(maxAbsDiff(to.step(o), fresh.step(o)), 0.0f) << k.from << " -> " << k.to;
    }
  }
}

// The rebuilt rings are the new weights' own: a Transformer-only model that takes over at step
// 350 then steps exactly as one that ran the new weights from the episode start (its keys and
// values at the last W-1 steps depend only on the last n_layers*(W-1) observations).
TEST(ContinueLayouts, test_rebuilt_rings_equal_a_run_of_the_new_weights_from_the_start) {
  const std::vector<float> obs = shapedObservations(420, 12);
  dmp::Policy old_run(load("transformer")), taken_over(load("transformer_seed8")),
      full_run(load("transformer_seed8")), fresh(load("transformer_seed8"));
  for (int t = 0; t < 350; ++t) {
    const float* o = obs.data() + static_cast<size_t>(t) * dmp::kObsDim;
    old_run.step(o);
    full_run.step(o);
  }
  ASSERT_TRUE(taken_over.continueFrom(old_run));
  float max_diff = 0.0f, memory_effect = 0.0f;
  for (int t = 350; t < 420; ++t) {
    const float* o = obs.data() + static_cast<size_t>(t) * dmp::kObsDim;
    const dmp::PolicyOutput want = full_run.step(o);
    max_diff = std::max(max_diff, maxAbsDiff(taken_over.step(o), want));
    memory_effect = std::max(memory_effect, maxAbsDiff(fresh.step(o), want));
  }
  EXPECT_LE(max_diff, 1e-5f);
  EXPECT_GT(memory_effect, 1e-3f);  // the steps before 350 matter: the match is not trivial
}

}  // namespace

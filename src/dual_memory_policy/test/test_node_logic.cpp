// The policy node's ROS-free decisions (src/node/node_logic.hpp): scan and odometry checks, the
// memory reset rule, the recorded policy step, latency statistics and the wall-clock throttle.
#include "loaded_policy.hpp"
#include "node_logic.hpp"

#include "dual_memory_policy/weight_file.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr double kInc = 2.0 * M_PI / 360.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(ScanGeometry, test_standard_360_beam_scan_is_accepted) {
  EXPECT_EQ(scanGeometryError(360, -M_PI, kInc, 0.06, 5.0), "");
}

TEST(ScanGeometry, test_other_fov_and_beam_count_are_accepted) {
  EXPECT_EQ(scanGeometryError(1081, -3.0 * M_PI / 4.0, 1.5 * M_PI / 1080.0, 0.1, 30.0), "");
}

TEST(ScanGeometry, test_non_positive_increment_is_refused_as_out_of_order) {
  EXPECT_NE(scanGeometryError(360, M_PI, -kInc, 0.06, 5.0).find("out of order"), std::string::npos);
  EXPECT_NE(scanGeometryError(360, -M_PI, 0.0, 0.06, 5.0).find("out of order"), std::string::npos);
}

TEST(ScanGeometry, test_non_finite_angles_are_refused) {
  EXPECT_NE(scanGeometryError(360, kNaN, kInc, 0.06, 5.0).find("non-finite"), std::string::npos);
  EXPECT_NE(scanGeometryError(360, -M_PI, kNaN, 0.06, 5.0).find("non-finite"), std::string::npos);
  EXPECT_NE(scanGeometryError(360, -M_PI, std::numeric_limits<double>::infinity(), 0.06, 5.0)
                .find("non-finite"),
            std::string::npos);
}

TEST(ScanGeometry, test_empty_scan_and_bad_range_limits_are_refused) {
  EXPECT_EQ(scanGeometryError(0, -M_PI, kInc, 0.06, 5.0), "no beams");
  EXPECT_NE(scanGeometryError(360, -M_PI, kInc, 0.06, kNaN).find("range"), std::string::npos);
  EXPECT_NE(scanGeometryError(360, -M_PI, kInc, 5.0, 0.06).find("range"), std::string::npos);
}

TEST(VehicleFromOdometry, test_finite_odometry_is_used_with_its_orientation_normalised) {
  const auto v = vehicleFromOdometry(Vector3(1, 2, 3), Vector3(0.5, 0, 0), Quaternion(2, 0, 0, 0));
  ASSERT_TRUE(v.has_value());
  EXPECT_DOUBLE_EQ(v->orientation.w, 1.0);
  EXPECT_DOUBLE_EQ(v->position_m.z, 3.0);
  EXPECT_DOUBLE_EQ(v->linear_velocity_body_mps.x, 0.5);
}

TEST(VehicleFromOdometry, test_non_finite_values_or_a_zero_quaternion_are_refused) {
  const Vector3 ok(0, 0, 0);
  const Quaternion unit(1, 0, 0, 0);
  EXPECT_FALSE(vehicleFromOdometry(Vector3(kNaN, 0, 0), ok, unit));
  EXPECT_FALSE(vehicleFromOdometry(ok, Vector3(0, 0, std::numeric_limits<double>::infinity()), unit));
  EXPECT_FALSE(vehicleFromOdometry(ok, ok, Quaternion(kNaN, 0, 0, 0)));
  EXPECT_FALSE(vehicleFromOdometry(ok, ok, Quaternion(0, 0, 0, 1e-7)));
}

EpisodeInfo ep(uint32_t id, uint32_t step, bool done = false) { return EpisodeInfo{id, step, done}; }

TEST(EpisodeMemoryRule, test_first_step_resets) {
  EpisodeMemoryRule rule(600);
  EXPECT_TRUE(rule.needsReset(std::nullopt, 0));
  EXPECT_TRUE(rule.needsReset(ep(1, 7), 0));
}

TEST(EpisodeMemoryRule, test_consecutive_steps_of_one_episode_keep_memory) {
  EpisodeMemoryRule rule(600);
  EXPECT_TRUE(rule.stepped(ep(1, 0), true));
  for (uint32_t s = 1; s < 10; ++s) {
    EXPECT_FALSE(rule.needsReset(ep(1, s), static_cast<int>(s)));
    EXPECT_FALSE(rule.stepped(ep(1, s), false));
  }
  EXPECT_EQ(rule.gaps(), 0u);
  EXPECT_EQ(rule.memoryStartStep(), 0u);
}

TEST(EpisodeMemoryRule, test_new_episode_id_step_zero_or_terminal_predecessor_resets) {
  EpisodeMemoryRule rule(600);
  rule.stepped(ep(1, 0), true);
  rule.stepped(ep(1, 1), false);
  EXPECT_TRUE(rule.needsReset(ep(2, 0), 2));
  EXPECT_TRUE(rule.needsReset(ep(2, 5), 2));  // id changed even without a step 0
  EXPECT_TRUE(rule.needsReset(ep(1, 0), 2));  // same id, step 0 (a restarted simulator)
  rule.stepped(ep(1, 2, /*done=*/true), false);
  EXPECT_TRUE(rule.needsReset(ep(1, 3), 3));  // whatever follows a terminal observation
}

TEST(EpisodeMemoryRule, test_memory_resets_at_t_max_like_the_core) {
  EpisodeMemoryRule rule(600);
  rule.stepped(ep(1, 0), true);
  EXPECT_FALSE(rule.needsReset(ep(1, 599), 599));
  EXPECT_TRUE(rule.needsReset(ep(1, 600), 600));
  EXPECT_TRUE(rule.needsReset(std::nullopt, 600));
  EXPECT_FALSE(rule.needsReset(std::nullopt, 599));
}

TEST(EpisodeMemoryRule, test_skipped_episode_step_counts_a_gap) {
  EpisodeMemoryRule rule(600);
  rule.stepped(ep(1, 0), true);
  rule.stepped(ep(1, 1), false);
  rule.stepped(ep(1, 3), false);
  EXPECT_EQ(rule.gaps(), 1u);
}

TEST(EpisodeMemoryRule, test_forced_reset_mid_episode_sets_memory_start_without_gap) {
  EpisodeMemoryRule rule(600);
  rule.stepped(ep(1, 0), true);
  rule.stepped(ep(1, 1), false);
  rule.memoryReset();  // e.g. a model swap
  EXPECT_TRUE(rule.stepped(ep(1, 5), false));
  EXPECT_EQ(rule.memoryStartStep(), 5u);
  EXPECT_EQ(rule.gaps(), 0u);
  EXPECT_FALSE(rule.stepped(ep(1, 6), false));
}

TEST(EpisodeMemoryRule, test_episode_information_appearing_late_realigns_memory) {
  EpisodeMemoryRule rule(600);
  rule.stepped(std::nullopt, true);
  EXPECT_FALSE(rule.needsReset(std::nullopt, 1));
  EXPECT_TRUE(rule.needsReset(ep(4, 12), 1));
}

TEST(LatencyWindow, test_empty_window_reports_zero_samples) {
  LatencyWindow w(10, 0.05);
  const LatencySummary s = w.summary();
  EXPECT_EQ(s.samples, 0u);
  EXPECT_EQ(s.total_samples, 0u);
  EXPECT_EQ(s.max_s, 0.0);
}

TEST(LatencyWindow, test_nearest_rank_median_p99_and_max_of_1_to_100) {
  LatencyWindow w(100, 0.05);
  for (int i = 1; i <= 100; ++i) w.add(i * 1e-3);
  const LatencySummary s = w.summary();
  EXPECT_EQ(s.samples, 100u);
  EXPECT_DOUBLE_EQ(s.median_s, 50e-3);
  EXPECT_DOUBLE_EQ(s.p99_s, 99e-3);
  EXPECT_DOUBLE_EQ(s.max_s, 100e-3);
  EXPECT_EQ(s.window_overruns, 50u);  // 51..100 ms are above 50 ms
  EXPECT_EQ(s.total_overruns, 50u);
}

TEST(LatencyWindow, test_window_keeps_only_the_latest_samples_but_totals_keep_all) {
  LatencyWindow w(4, 0.05);
  w.add(0.2);  // overrun, then pushed out of the window
  for (int i = 0; i < 4; ++i) w.add(0.001 * (i + 1));
  const LatencySummary s = w.summary();
  EXPECT_EQ(s.samples, 4u);
  EXPECT_DOUBLE_EQ(s.max_s, 0.004);
  EXPECT_DOUBLE_EQ(s.median_s, 0.002);
  EXPECT_EQ(s.window_overruns, 0u);
  EXPECT_EQ(s.total_overruns, 1u);
  EXPECT_EQ(s.total_samples, 5u);
}

TEST(WallThrottle, test_messages_within_period_are_held_back_and_counted) {
  using std::chrono::milliseconds;
  const auto t0 = std::chrono::steady_clock::time_point() + std::chrono::hours(1);
  WallThrottle t(0.1);
  EXPECT_TRUE(t.ready(t0));
  EXPECT_FALSE(t.ready(t0 + milliseconds(10)));
  EXPECT_FALSE(t.ready(t0 + milliseconds(99)));
  EXPECT_TRUE(t.ready(t0 + milliseconds(100)));
  EXPECT_EQ(t.suppressed(), 2u);
  EXPECT_TRUE(t.ready(t0 + milliseconds(250)));
  EXPECT_EQ(t.suppressed(), 0u);
}

StepRecord recordFor(const Policy& policy) {
  StepRecord rec;
  const auto lstm = static_cast<size_t>(policy.config().lstmStateSize());
  rec.lstm_h_before.resize(lstm);
  rec.lstm_c_before.resize(lstm);
  rec.obs.fill(0.5f);
  return rec;
}

TEST(StepAndRecord, test_deterministic_step_records_the_mean_and_its_log_prob) {
  Policy policy(WeightFile::load(std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw"));
  StepRecord rec = recordFor(policy);
  EXPECT_TRUE(stepAndRecord(policy, nullptr, rec));
  EXPECT_EQ(rec.u, rec.mean);
  EXPECT_FLOAT_EQ(rec.log_prob, gaussianLogProb(rec.mean, rec.mean, rec.log_std));
  EXPECT_TRUE(rec.lstm_h_before.empty());
}

TEST(StepAndRecord, test_lstm_state_is_recorded_before_the_step) {
  Policy policy(WeightFile::load(std::string(DMP_TEST_DATA_DIR) + "/lstm.uavw"));
  StepRecord rec = recordFor(policy);
  ASSERT_FALSE(rec.lstm_h_before.empty());
  ASSERT_TRUE(stepAndRecord(policy, nullptr, rec));
  for (float h : rec.lstm_h_before) EXPECT_EQ(h, 0.0f) << "fresh memory before the first step";
  const Eigen::VectorXf h_after = policy.lstmHidden();
  ASSERT_TRUE(stepAndRecord(policy, nullptr, rec));
  for (Eigen::Index i = 0; i < h_after.size(); ++i) {
    EXPECT_EQ(rec.lstm_h_before[static_cast<size_t>(i)], h_after[i]);
  }
}

TEST(StepAndRecord, test_explore_step_samples_u_and_scores_it) {
  Policy policy(WeightFile::load(std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw"));
  GaussianSampler sampler(7);
  StepRecord rec = recordFor(policy);
  ASSERT_TRUE(stepAndRecord(policy, &sampler, rec));
  EXPECT_NE(rec.u, rec.mean);
  EXPECT_FLOAT_EQ(rec.log_prob, gaussianLogProb(rec.u, rec.mean, rec.log_std));
}

TEST(SamplerSeed, test_a_given_seed_is_kept_and_zero_draws_one) {
  EXPECT_EQ(samplerSeed(42), 42u);
  EXPECT_NE(samplerSeed(0), samplerSeed(0));
}

TEST(ReloadWeights, test_valid_file_is_accepted_and_offered) {
  ModelSwap<LoadedPolicy> swap(loadPolicy(std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw"));
  const std::string path = std::string(DMP_TEST_DATA_DIR) + "/lstm.uavw";
  const ReloadReply r = reloadWeights(path, false, 0, swap);
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.message.rfind("accepted lstm, ", 0), 0u) << r.message;
  ASSERT_TRUE(swap.adoptPending());
  EXPECT_EQ(swap.current()->path, path);
}

TEST(ReloadWeights, test_bad_file_is_refused_with_the_reason_and_the_flying_version) {
  ModelSwap<LoadedPolicy> swap(loadPolicy(std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw"));
  const ReloadReply r = reloadWeights("/nonexistent/policy.uavw", false, 5, swap);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.version, 5u);
  EXPECT_NE(r.message.find("refused /nonexistent/policy.uavw: "), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("; still flying version 5"), std::string::npos);
  EXPECT_FALSE(swap.adoptPending());
}

TEST(ReloadWeights, test_streaming_refuses_every_file) {
  ModelSwap<LoadedPolicy> swap(loadPolicy(std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw"));
  const ReloadReply r = reloadWeights(std::string(DMP_TEST_DATA_DIR) + "/lstm.uavw", true, 3, swap);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.version, 3u);
  EXPECT_NE(r.message.find("streaming (~stream)"), std::string::npos);
  EXPECT_FALSE(swap.adoptPending());
}

TEST(AllFinite, test_nan_or_inf_component_is_detected) {
  EXPECT_TRUE(allFinite(Action{0.f, 1.f, -1.f, 2.f}));
  EXPECT_FALSE(allFinite(Action{0.f, std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f}));
  EXPECT_FALSE(allFinite(Action{0.f, 0.f, 0.f, -std::numeric_limits<float>::infinity()}));
}

TEST(GoalMessage, test_a_finite_position_in_a_named_frame_is_usable) {
  EXPECT_EQ(goalError("map", 28.5, 0.0, 1.5), "");
  EXPECT_EQ(goalError("uav0/odom", -1.0, 2.0, 0.0), "");
}

TEST(GoalMessage, test_no_frame_or_a_non_finite_position_is_refused) {
  EXPECT_NE(goalError("", 1.0, 0.0, 1.0).find("frame_id"), std::string::npos);
  EXPECT_EQ(goalError("map", kNaN, 0.0, 1.0), "non-finite position");
  EXPECT_EQ(goalError("map", 1.0, std::numeric_limits<double>::infinity(), 1.0), "non-finite position");
}

TEST(ActionScale, test_scales_in_zero_exclusive_to_one_are_usable) {
  EXPECT_EQ(actionScaleError(1.0, false), "");
  EXPECT_EQ(actionScaleError(0.25, false), "");
  EXPECT_EQ(actionScaleError(1e-3, false), "");
  EXPECT_EQ(actionScaleError(1.0, true), "");
}

TEST(ActionScale, test_zero_negative_above_one_and_nan_are_refused_with_the_value) {
  for (const double bad : {0.0, -0.5, 1.01, kNaN, std::numeric_limits<double>::infinity()}) {
    const std::string error = actionScaleError(bad, false);
    EXPECT_NE(error.find("action_scale must be in (0, 1]"), std::string::npos) << bad << ": " << error;
  }
  EXPECT_EQ(actionScaleError(0.0, false), "action_scale must be in (0, 1], got 0");
}

TEST(ActionScale, test_streaming_refuses_anything_but_one) {
  EXPECT_NE(actionScaleError(0.5, true).find("~stream"), std::string::npos);
}

TEST(ActionScale, test_every_component_is_scaled) {
  const Action sp = scaledSetpoint(Action{3.f, -1.f, 0.5f, -0.8f}, 0.5);
  EXPECT_EQ(sp, (Action{1.5f, -0.5f, 0.25f, -0.4f}));
  EXPECT_EQ(scaledSetpoint(Action{3.f, -1.f, 0.5f, -0.8f}, 1.0), (Action{3.f, -1.f, 0.5f, -0.8f}));
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy

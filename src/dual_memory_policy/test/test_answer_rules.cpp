// How a matched scan is answered (src/node/answer_rules.hpp).
#include "answer_rules.hpp"

#include <gtest/gtest.h>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr bool kStream = true;
constexpr bool kEnabled = true;
constexpr bool kTerminal = true;
constexpr bool kReset = true;
constexpr bool kFinite = true;

EpisodeInfo ep(uint32_t id, uint32_t step, bool done = false) { return EpisodeInfo{id, step, done}; }

TEST(AnswerRules, test_stamp_of_the_last_step_is_a_duplicate_and_repeats_the_last_answer) {
  AnswerRules rules(600, !kStream, kEnabled);
  EXPECT_FALSE(rules.isDuplicate(100));
  EXPECT_FALSE(rules.republishesLast()) << "nothing answered yet";
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite);
  rules.answered(false);
  EXPECT_TRUE(rules.isDuplicate(100));
  EXPECT_TRUE(rules.republishesLast());
  EXPECT_FALSE(rules.isDuplicate(200));
  EXPECT_EQ(rules.counters().duplicate_scans, 1u);
  EXPECT_EQ(rules.counters().published, 1u) << "a repeated answer is not counted again";
}

TEST(AnswerRules, test_zero_answer_without_a_step_is_not_repeated_as_duplicate) {
  AnswerRules rules(600, !kStream, kEnabled);
  rules.answered(true);  // no goal: no step
  EXPECT_FALSE(rules.isDuplicate(100));
}

TEST(AnswerRules, test_disabled_duplicate_is_not_republished) {
  AnswerRules rules(600, !kStream, !kEnabled);
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite);
  rules.answered(false);
  EXPECT_TRUE(rules.isDuplicate(100));
  EXPECT_FALSE(rules.republishesLast());
}

TEST(AnswerRules, test_stream_joins_each_observation_stamp_once) {
  AnswerRules rules(600, kStream, kEnabled);
  EXPECT_TRUE(rules.joinsOutcome(100));
  EXPECT_FALSE(rules.joinsOutcome(100)) << "a withheld scan answered again";
  EXPECT_TRUE(rules.joinsOutcome(200));
  AnswerRules flying(600, !kStream, kEnabled);
  EXPECT_FALSE(flying.joinsOutcome(100));
}

TEST(AnswerRules, test_streaming_terminal_observation_keeps_the_old_model_and_skips_the_quota) {
  AnswerRules stream(600, kStream, kEnabled);
  EXPECT_FALSE(stream.adoptsModel(true));
  EXPECT_TRUE(stream.adoptsModel(false));
  EXPECT_FALSE(stream.streamed(true));
  EXPECT_TRUE(stream.streamed(false));
  AnswerRules flying(600, !kStream, kEnabled);
  EXPECT_TRUE(flying.adoptsModel(true));
  EXPECT_FALSE(flying.streamed(false));
}

TEST(AnswerRules, test_quota_used_up_withholds_and_counts_each_stamp_once) {
  AnswerRules rules(600, kStream, kEnabled);
  EXPECT_FALSE(rules.withholds(100, false));
  EXPECT_FALSE(rules.withholding());
  EXPECT_TRUE(rules.withholds(200, true));
  EXPECT_TRUE(rules.withholds(200, true)) << "woken, the quota still used up";
  EXPECT_TRUE(rules.withholding());
  EXPECT_EQ(rules.counters().withheld_scans, 1u);
  EXPECT_FALSE(rules.withholds(200, false)) << "a new version answers it";
  EXPECT_FALSE(rules.withholding());
  EXPECT_TRUE(rules.withholds(300, true));
  EXPECT_EQ(rules.counters().withheld_scans, 2u);
}

TEST(AnswerRules, test_memory_resets_before_first_step_new_episode_and_stream_break) {
  AnswerRules rules(600, kStream, kEnabled);
  EXPECT_TRUE(rules.resetsBeforeStep(ep(1, 0), 0, false));
  EXPECT_TRUE(rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite).memory_reset);
  EXPECT_FALSE(rules.resetsBeforeStep(ep(1, 1), 1, false));
  EXPECT_TRUE(rules.resetsBeforeStep(ep(1, 1), 1, true)) << "the stream cannot continue";
  EXPECT_TRUE(rules.resetsBeforeStep(ep(2, 0), 1, false));
  EXPECT_EQ(rules.counters().memory_resets, 3u);
}

TEST(AnswerRules, test_non_finite_output_answers_zero_and_restarts_the_memory) {
  AnswerRules rules(600, !kStream, kEnabled);
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite);
  const StepVerdict bad = rules.stepped(200, ep(1, 1), !kTerminal, !kReset, !kFinite);
  EXPECT_TRUE(bad.publish_zero);
  EXPECT_FALSE(bad.memory_reset) << "this step still ran on the old memory";
  EXPECT_EQ(rules.counters().nonfinite_outputs, 1u);
  EXPECT_EQ(rules.counters().memory_resets, 1u);
  const StepVerdict next = rules.stepped(300, ep(1, 2), !kTerminal, !kReset, kFinite);
  EXPECT_FALSE(next.publish_zero);
  EXPECT_TRUE(next.memory_reset);
  EXPECT_EQ(rules.memoryStartStep(), 2u);
  EXPECT_EQ(rules.counters().steps, 3u);
}

TEST(AnswerRules, test_non_finite_output_is_reported_once) {
  AnswerRules rules(600, !kStream, kEnabled);
  EXPECT_FALSE(rules.nonfiniteSinceLastReport());
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, !kFinite);
  EXPECT_TRUE(rules.nonfiniteSinceLastReport());
  EXPECT_FALSE(rules.nonfiniteSinceLastReport());
}

TEST(AnswerRules, test_other_memory_reset_is_counted_and_marks_the_next_step) {
  AnswerRules rules(600, !kStream, kEnabled);
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite);
  rules.memoryReset();  // sensors back, or a swap to another memory layout
  EXPECT_EQ(rules.counters().memory_resets, 1u);
  EXPECT_TRUE(rules.stepped(200, ep(1, 5), !kTerminal, !kReset, kFinite).memory_reset);
  EXPECT_EQ(rules.gaps(), 0u) << "a fresh memory has no gap";
}

TEST(AnswerRules, test_episode_skipping_a_step_is_a_gap) {
  AnswerRules rules(600, !kStream, kEnabled);
  rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite);
  EXPECT_FALSE(rules.stepped(200, ep(1, 1), !kTerminal, !kReset, kFinite).gap);
  EXPECT_TRUE(rules.stepped(300, ep(1, 3), !kTerminal, !kReset, kFinite).gap);
  EXPECT_EQ(rules.gaps(), 1u);
}

TEST(AnswerRules, test_streamed_finite_step_is_handed_over_and_terminal_one_gives_its_value) {
  using ToStream = StepVerdict::ToStream;
  AnswerRules rules(600, kStream, kEnabled);
  EXPECT_EQ(rules.stepped(100, ep(1, 0), !kTerminal, kReset, kFinite).to_stream, ToStream::kActed);
  EXPECT_EQ(rules.stepped(200, ep(1, 1), !kTerminal, !kReset, !kFinite).to_stream,
            ToStream::kNothing) << "a non-finite step is not streamed";
  EXPECT_EQ(rules.stepped(300, ep(1, 2, true), kTerminal, kReset, kFinite).to_stream,
            ToStream::kTerminalValue);
  AnswerRules flying(600, !kStream, kEnabled);
  EXPECT_EQ(flying.stepped(100, ep(1, 0), kTerminal, kReset, kFinite).to_stream,
            ToStream::kNothing);
}

TEST(AnswerRules, test_answers_are_published_and_counted_only_while_enabled) {
  AnswerRules rules(600, !kStream, !kEnabled);
  EXPECT_FALSE(rules.answered(false));
  EXPECT_FALSE(rules.watchdogZero());
  rules.setEnabled(true, false);
  EXPECT_TRUE(rules.answered(false));
  EXPECT_TRUE(rules.answered(true));
  EXPECT_TRUE(rules.watchdogZero());
  EXPECT_EQ(rules.counters().published, 2u) << "one of them on ~enable";
  EXPECT_EQ(rules.counters().zero_setpoints, 2u);
}

TEST(AnswerRules, test_enable_publishes_the_answer_made_while_disabled_once) {
  AnswerRules rules(600, !kStream, !kEnabled);
  EXPECT_FALSE(rules.setEnabled(true, false)) << "no answer yet";
  rules.setEnabled(false, false);
  rules.answered(false);
  EXPECT_TRUE(rules.setEnabled(true, false));
  EXPECT_FALSE(rules.setEnabled(true, false)) << "already enabled";
  EXPECT_EQ(rules.counters().published, 1u);
  rules.setEnabled(false, false);
  EXPECT_FALSE(rules.setEnabled(true, false)) << "that answer went out already";
}

TEST(AnswerRules, test_enable_during_a_silence_publishes_nothing) {
  AnswerRules rules(600, !kStream, !kEnabled);
  rules.answered(false);
  EXPECT_FALSE(rules.setEnabled(true, true));
  EXPECT_TRUE(rules.enabled());
  EXPECT_EQ(rules.counters().published, 0u);
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy

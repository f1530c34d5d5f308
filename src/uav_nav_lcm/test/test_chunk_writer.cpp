#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "uav_nav_lcm/chunk_writer.hpp"

namespace {

using uav_nav_lcm::ChunkWriter;
using uav_nav_lcm::EndReason;
using uav_nav_lcm::EpisodeEnd;
using uav_nav_lcm::StepRecord;

constexpr int kObs = 369;
constexpr int kLstm = 128;
// uav_sim::EpisodeOutcome codes (opaque to this library).
constexpr int8_t kSuccess = 1, kCrashedTilt = 3, kTimeout = 10;

struct Recorder {
  std::vector<uavnav::rollout_chunk> chunks;
  ChunkWriter::Sink sink() {
    return [this](const uavnav::rollout_chunk& c) { chunks.push_back(c); };
  }
};

struct StepSource {
  std::vector<float> obs = std::vector<float>(kObs);
  std::vector<float> h = std::vector<float>(kLstm);
  std::vector<float> c = std::vector<float>(kLstm);
  StepRecord at(int t, int version = 0) {
    for (int j = 0; j < kObs; ++j) obs[static_cast<std::size_t>(j)] = static_cast<float>(t * 1000 + j);
    std::fill(h.begin(), h.end(), static_cast<float>(t));
    std::fill(c.begin(), c.end(), static_cast<float>(-t));
    StepRecord s;
    s.obs = obs.data();
    s.value = 10.0f * static_cast<float>(t);
    s.log_prob = -static_cast<float>(t);
    s.reward = 1.0f;
    s.policy_version = version;
    s.lstm_h = h.data();
    s.lstm_c = c.data();
    return s;
  }
};

float obsAt(const uavnav::rollout_chunk& c, int row, int col) {
  float v;
  std::memcpy(&v, c.obs.data() + (static_cast<std::size_t>(row) * kObs + static_cast<std::size_t>(col)) * sizeof(float), sizeof(float));
  return v;
}

ChunkWriter makeWriter(Recorder* rec) { return ChunkWriter({9, 77, kObs, kLstm, 32}, rec->sink()); }

TEST(ChunkWriter, test_seventy_steps_give_chunks_of_32_32_6_with_sequences_and_bootstraps) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(5);
  for (int t = 0; t < 70; ++t) {
    StepRecord s = src.at(t);
    s.truncated = t == 69;
    w.addStep(s);
  }
  ASSERT_EQ(rec.chunks.size(), 2u);  // the second full chunk waits for step 64's value
  EXPECT_TRUE(w.endEpisode(EndReason::kTimeLimit, 123.0f, EpisodeEnd{kTimeout, {4.5f, -0.25f, 1.5f}, 7, 6}));
  ASSERT_EQ(rec.chunks.size(), 3u);
  const int sizes[] = {32, 32, 6};
  for (int i = 0; i < 3; ++i) {
    const auto& c = rec.chunks[static_cast<std::size_t>(i)];
    EXPECT_EQ(c.n, sizes[i]);
    EXPECT_EQ(c.sequence, i);
    EXPECT_EQ(c.first_step, 32 * i);
    EXPECT_EQ(c.episode_id, 5);
    EXPECT_EQ(c.producer_id, 9);
    EXPECT_EQ(c.run_id, 77);
    EXPECT_EQ(c.obs_length, c.n * kObs * 4);
    EXPECT_EQ(obsAt(c, 1, 7), static_cast<float>((32 * i + 1) * 1000 + 7));
    EXPECT_EQ(c.lstm_h[0], static_cast<float>(32 * i));  // state before the chunk's first step
    EXPECT_EQ(c.lstm_c[127], static_cast<float>(-32 * i));
  }
  EXPECT_EQ(rec.chunks[0].bootstrap_value, 320.0f);  // value of step 32
  EXPECT_EQ(rec.chunks[1].bootstrap_value, 640.0f);
  EXPECT_EQ(rec.chunks[2].bootstrap_value, 123.0f);
  EXPECT_EQ(rec.chunks[0].end_reason, 0);
  EXPECT_EQ(rec.chunks[2].end_reason, static_cast<int8_t>(EndReason::kTimeLimit));
  EXPECT_EQ(rec.chunks[2].truncated.back(), 1);
  EXPECT_EQ(rec.chunks[0].end_outcome, 0);
  EXPECT_EQ(rec.chunks[0].end_position[0], 0.0f);
  EXPECT_EQ(rec.chunks[2].end_outcome, kTimeout);
  EXPECT_EQ(rec.chunks[2].end_position[0], 4.5f);
  EXPECT_EQ(rec.chunks[2].end_position[1], -0.25f);
  EXPECT_EQ(rec.chunks[2].end_position[2], 1.5f);
  for (int i = 0; i < 2; ++i) {  // chunks that do not end the episode carry 0, like end_outcome
    EXPECT_EQ(rec.chunks[static_cast<std::size_t>(i)].end_layout, 0);
    EXPECT_EQ(rec.chunks[static_cast<std::size_t>(i)].end_movers, 0);
  }
  EXPECT_EQ(rec.chunks[2].end_layout, 7);
  EXPECT_EQ(rec.chunks[2].end_movers, 6);
  EXPECT_EQ(rec.chunks[2].schema_version, uav_nav_lcm::kChunkSchemaVersion);
  EXPECT_LT(uav_nav_lcm::encodeChunk(rec.chunks[0]).size(), 60000u);
}

TEST(ChunkWriter, test_terminal_end_has_zero_bootstrap_and_requires_terminated_flag) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(1);
  w.addStep(src.at(0));
  EXPECT_THROW(w.endEpisode(EndReason::kCrashed, 0.0f, EpisodeEnd{kCrashedTilt, {}}), std::invalid_argument);
  StepRecord last = src.at(1);
  last.terminated = true;
  w.addStep(last);
  EXPECT_THROW(w.addStep(src.at(2)), std::logic_error);
  EXPECT_TRUE(w.endEpisode(EndReason::kReachedGoal, 99.0f, EpisodeEnd{kSuccess, {28.4f, 0.1f, 1.6f}}));
  ASSERT_EQ(rec.chunks.size(), 1u);
  EXPECT_EQ(rec.chunks[0].bootstrap_value, 0.0f);
  EXPECT_EQ(rec.chunks[0].end_reason, static_cast<int8_t>(EndReason::kReachedGoal));
  EXPECT_EQ(rec.chunks[0].terminated[1], 1);
}

TEST(ChunkWriter, test_flush_emits_partial_chunk_with_nan_bootstrap_and_episode_continues) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(2);
  for (int t = 0; t < 10; ++t) w.addStep(src.at(t, 4));
  w.flush();
  ASSERT_EQ(rec.chunks.size(), 1u);
  EXPECT_EQ(rec.chunks[0].n, 10);
  EXPECT_TRUE(std::isnan(rec.chunks[0].bootstrap_value));
  for (int t = 10; t < 12; ++t) w.addStep(src.at(t, 5));
  w.flush();
  ASSERT_EQ(rec.chunks.size(), 2u);
  EXPECT_EQ(rec.chunks[1].first_step, 10);
  EXPECT_EQ(rec.chunks[1].policy_version, 5);
  EXPECT_EQ(rec.chunks[1].lstm_h[0], 10.0f);
}

TEST(ChunkWriter, test_policy_version_change_splits_chunk_with_nan_bootstrap) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(3);
  for (int t = 0; t < 5; ++t) w.addStep(src.at(t, 1));
  w.addStep(src.at(5, 2));
  ASSERT_EQ(rec.chunks.size(), 1u);
  EXPECT_EQ(rec.chunks[0].n, 5);
  EXPECT_EQ(rec.chunks[0].policy_version, 1);
  EXPECT_TRUE(std::isnan(rec.chunks[0].bootstrap_value));
}

TEST(ChunkWriter, test_memory_reset_starts_a_chunk_whose_memory_start_is_its_first_step) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(4);
  for (int t = 0; t < 7; ++t) w.addStep(src.at(t));
  w.resetMemory();
  for (int t = 7; t < 9; ++t) w.addStep(src.at(t));
  w.flush();
  ASSERT_EQ(rec.chunks.size(), 2u);
  EXPECT_EQ(rec.chunks[0].memory_start, 0);
  EXPECT_EQ(rec.chunks[0].bootstrap_value, 70.0f);
  EXPECT_EQ(rec.chunks[1].first_step, 7);
  EXPECT_EQ(rec.chunks[1].memory_start, 7);
}

TEST(ChunkWriter, test_writers_sharing_a_sequence_counter_number_chunks_without_repeats) {
  Recorder rec;
  auto seq = std::make_shared<uav_nav_lcm::SequenceCounter>();
  ChunkWriter a({1, 2, kObs, 0, 32}, rec.sink(), seq);
  ChunkWriter b({1, 2, kObs, 0, 32}, rec.sink(), seq);
  StepSource src;
  a.beginEpisode(10);
  b.beginEpisode(11);
  for (int t = 0; t < 3; ++t) {
    a.addStep(src.at(t));
    b.addStep(src.at(t));
    a.flush();
    b.flush();
  }
  ASSERT_EQ(rec.chunks.size(), 6u);
  for (std::size_t i = 0; i < rec.chunks.size(); ++i) {
    EXPECT_EQ(rec.chunks[i].sequence, static_cast<int64_t>(i));
    EXPECT_EQ(rec.chunks[i].lstm_dim, 0);
  }
}

TEST(ChunkWriter, test_end_outcome_is_required_for_a_simulator_end_and_refused_for_a_producer_end) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(8);
  StepRecord s = src.at(0);
  s.truncated = true;
  w.addStep(s);
  EXPECT_THROW(w.endEpisode(EndReason::kTimeLimit, 1.0f, EpisodeEnd{}), std::invalid_argument);
  EXPECT_THROW(w.endEpisode(EndReason::kProducer, 1.0f, EpisodeEnd{kTimeout, {}}), std::invalid_argument);
  EXPECT_THROW(w.endEpisode(EndReason::kTimeLimit, 1.0f, EpisodeEnd{kTimeout, {std::nanf(""), 0.0f, 0.0f}}),
               std::invalid_argument);
  EXPECT_TRUE(rec.chunks.empty());
  EXPECT_TRUE(w.endEpisode(EndReason::kTimeLimit, 1.0f, EpisodeEnd{kTimeout, {}}));
  EXPECT_EQ(rec.chunks.size(), 1u);
}

TEST(ChunkWriter, test_end_layout_and_movers_below_minus_one_are_refused) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(8);
  StepRecord s = src.at(0);
  s.terminated = true;
  w.addStep(s);
  EXPECT_THROW(w.endEpisode(EndReason::kReachedGoal, 0.0f, EpisodeEnd{kSuccess, {}, -2, 0}), std::invalid_argument);
  EXPECT_THROW(w.endEpisode(EndReason::kReachedGoal, 0.0f, EpisodeEnd{kSuccess, {}, 3, -2}), std::invalid_argument);
  EXPECT_TRUE(rec.chunks.empty());
  EXPECT_TRUE(w.endEpisode(EndReason::kReachedGoal, 0.0f, EpisodeEnd{kSuccess, {}, 3, 0}));
  ASSERT_EQ(rec.chunks.size(), 1u);
  EXPECT_EQ(rec.chunks[0].end_layout, 3);
  EXPECT_EQ(rec.chunks[0].end_movers, 0);
}

TEST(ChunkWriter, test_truncation_needs_finite_bootstrap_and_producer_end_marks_truncated) {
  Recorder rec;
  ChunkWriter w = makeWriter(&rec);
  StepSource src;
  w.beginEpisode(6);
  w.addStep(src.at(0));
  EXPECT_THROW(w.endEpisode(EndReason::kProducer, std::nanf(""), EpisodeEnd{}), std::invalid_argument);
  EXPECT_TRUE(w.endEpisode(EndReason::kProducer, 5.0f, EpisodeEnd{0, {3.0f, 0.0f, 1.0f}}));
  ASSERT_EQ(rec.chunks.size(), 1u);
  EXPECT_EQ(rec.chunks[0].truncated[0], 1);
  EXPECT_EQ(rec.chunks[0].end_outcome, 0);
  EXPECT_EQ(rec.chunks[0].end_position[0], 3.0f);
  EXPECT_EQ(rec.chunks[0].end_layout, -1);  // EpisodeEnd's default: unknown
  EXPECT_EQ(rec.chunks[0].end_movers, -1);
  EXPECT_EQ(rec.chunks[0].bootstrap_value, 5.0f);
  EXPECT_THROW(w.addStep(src.at(1)), std::logic_error);  // no episode
}

}  // namespace

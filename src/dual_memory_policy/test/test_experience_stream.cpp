// ExperienceStream (the policy node's training producer) without ROS or sockets: the join of a
// step with the outcome reported with the next observation, chunks, end reasons and bootstraps,
// the step quota, version changes mid-episode, broken episodes; and the announced-file loader.
#include "experience_streamer.hpp"

#include "dual_memory_policy/announced_weights.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace dual_memory_policy {
namespace node {
namespace {

constexpr int kLstm = 128;
// uav_sim::EpisodeOutcome codes as EpisodeStep.outcome carries them.
constexpr uint8_t kSuccess = 1, kCrashedPress = 4, kOutRoof = 8, kTimeout = 10;

struct Sent {
  uavnav::rollout_chunk chunk;
  int64_t session_id;
};

struct Harness {
  std::vector<Sent> sent;
  std::vector<std::pair<uavnav::producer_status, int64_t>> statuses;
  ExperienceStream stream{100, 4242,
                          [this](const uavnav::rollout_chunk& c, int64_t session) { sent.push_back({c, session}); },
                          [this](const uavnav::producer_status& m, int64_t session) {
                            statuses.emplace_back(m, session);
                          }};
  uint32_t episode_id = 2;

  // The node's record of a policy step on observation `step` of the current episode.
  StepRecord record(uint32_t step, int32_t version, bool memory_reset) const {
    StepRecord r;
    r.policy_version = static_cast<uint64_t>(version);
    r.episode = EpisodeInfo{episode_id, step, false};
    r.memory_reset = memory_reset;
    for (int j = 0; j < kObsDim; ++j) r.obs[static_cast<size_t>(j)] = static_cast<float>(step * 1000 + j);
    r.u = {0.1f * static_cast<float>(step), -0.2f, 0.3f, -0.4f};
    r.log_prob = -static_cast<float>(step) - 0.5f;
    r.value = 10.0f + static_cast<float>(step);
    r.lstm_h_before.assign(kLstm, static_cast<float>(step));
    r.lstm_c_before.assign(kLstm, -static_cast<float>(step));
    return r;
  }
  // The simulator's episode message of observation `step`: the outcome of step - 1.
  StepOutcome outcome(uint32_t step) const {
    StepOutcome o;
    o.episode_id = episode_id;
    o.step = step;
    o.reward = 0.5f * static_cast<float>(step);
    o.reward_terms = {0.0f, 0.0f, -0.01f, -0.02f, 0.5f * static_cast<float>(step) + 0.03f};
    return o;
  }
  // Observations first..last-1 of a running episode, each joined and acted on.
  void run(uint32_t first, uint32_t last, int32_t version) {
    for (uint32_t k = first; k < last; ++k) {
      const StepOutcome o = outcome(k);
      if (k > 0) stream.observe(&o);
      ASSERT_TRUE(stream.mayAct()) << "step " << k;
      stream.acted(record(k, version, k == first));
    }
  }
};

float obsAt(const uavnav::rollout_chunk& c, int row, int col) {
  float v;
  std::memcpy(&v, c.obs.data() + (static_cast<size_t>(row) * kObsDim + static_cast<size_t>(col)) * sizeof(float),
              sizeof(float));
  return v;
}

TEST(ExperienceStream, test_step_is_joined_with_the_outcome_of_the_next_observation) {
  Harness h;
  h.stream.onPolicyAdopted({77, 3, 1000}, kLstm);
  h.run(0, 5, 3);
  StepOutcome end = h.outcome(5);
  end.terminated = true;
  end.reached_goal = true;
  end.outcome = kSuccess;
  end.position_m = {28.25f, -0.5f, 1.75f};
  end.layout_id = 9;
  EXPECT_EQ(h.stream.observe(&end), ExperienceStream::Joined::kEnded);
  ASSERT_EQ(h.sent.size(), 1u);
  const uavnav::rollout_chunk& c = h.sent[0].chunk;
  EXPECT_EQ(h.sent[0].session_id, 77);
  EXPECT_EQ(c.n, 5);
  EXPECT_EQ(c.producer_id, 100);
  EXPECT_EQ(c.run_id, 4242);
  EXPECT_EQ(c.first_step, 0);
  EXPECT_EQ(c.policy_version, 3);
  for (int i = 0; i < 5; ++i) {
    const auto s = static_cast<size_t>(i);
    // step i: observation i, its action and value, and the reward reported with observation i+1
    EXPECT_EQ(obsAt(c, i, 7), static_cast<float>(i * 1000 + 7));
    EXPECT_FLOAT_EQ(c.u[s][0], 0.1f * static_cast<float>(i));
    EXPECT_FLOAT_EQ(c.log_prob[s], -static_cast<float>(i) - 0.5f);
    EXPECT_FLOAT_EQ(c.value[s], 10.0f + static_cast<float>(i));
    EXPECT_FLOAT_EQ(c.reward[s], 0.5f * static_cast<float>(i + 1));
    EXPECT_FLOAT_EQ(c.reward_terms[s][4], 0.5f * static_cast<float>(i + 1) + 0.03f);
    EXPECT_EQ(c.terminated[s] != 0, i == 4);
  }
  EXPECT_EQ(c.end_reason, static_cast<int8_t>(uav_nav_lcm::EndReason::kReachedGoal));
  EXPECT_EQ(c.end_outcome, kSuccess);
  EXPECT_EQ(c.end_position[0], 28.25f);
  EXPECT_EQ(c.end_position[1], -0.5f);
  EXPECT_EQ(c.end_position[2], 1.75f);
  EXPECT_EQ(c.end_layout, 9);
  EXPECT_EQ(c.end_movers, -1);  // the episode message does not say: unknown
  EXPECT_EQ(c.bootstrap_value, 0.0f);
  EXPECT_EQ(h.stream.counters().steps, 5u);
  EXPECT_EQ(h.stream.counters().episodes, 1u);
}

TEST(ExperienceStream, test_crash_and_out_of_bounds_end_with_their_reasons) {
  for (const bool out : {false, true}) {
    Harness h;
    h.stream.onPolicyAdopted({1, 0, 100}, kLstm);
    h.run(0, 3, 0);
    StepOutcome end = h.outcome(3);
    end.terminated = true;
    end.out_of_bounds = out;
    end.outcome = out ? kOutRoof : kCrashedPress;
    EXPECT_EQ(h.stream.observe(&end), ExperienceStream::Joined::kEnded);
    ASSERT_EQ(h.sent.size(), 1u);
    EXPECT_EQ(h.sent[0].chunk.end_reason,
              static_cast<int8_t>(out ? uav_nav_lcm::EndReason::kOutOfBounds : uav_nav_lcm::EndReason::kCrashed));
    EXPECT_EQ(h.sent[0].chunk.end_outcome, out ? kOutRoof : kCrashedPress);
  }
}

TEST(ExperienceStream, test_truncated_episode_bootstraps_from_the_terminal_observation_value) {
  Harness h;
  h.stream.onPolicyAdopted({1, 0, 100}, kLstm);
  h.run(0, 4, 0);
  StepOutcome end = h.outcome(4);
  end.truncated = true;
  end.outcome = kTimeout;
  end.position_m = {7.0f, 0.5f, 1.5f};
  end.layout_id = 104;
  EXPECT_EQ(h.stream.observe(&end), ExperienceStream::Joined::kAwaitsBootstrap);
  EXPECT_TRUE(h.sent.empty());
  h.stream.terminalValue(-7.25f);
  ASSERT_EQ(h.sent.size(), 1u);
  const uavnav::rollout_chunk& c = h.sent[0].chunk;
  EXPECT_EQ(c.n, 4);
  EXPECT_EQ(c.end_reason, static_cast<int8_t>(uav_nav_lcm::EndReason::kTimeLimit));
  EXPECT_EQ(c.truncated[3], 1);
  EXPECT_FLOAT_EQ(c.bootstrap_value, -7.25f);
  EXPECT_EQ(c.end_outcome, kTimeout);
  EXPECT_EQ(c.end_position[0], 7.0f);
  EXPECT_EQ(c.end_layout, 104);
  EXPECT_EQ(c.end_movers, -1);
}

TEST(ExperienceStream, test_an_ending_step_without_its_outcome_code_abandons_the_episode) {
  Harness h;
  h.stream.onPolicyAdopted({1, 0, 100}, kLstm);
  h.run(0, 3, 0);
  StepOutcome end = h.outcome(3);
  end.terminated = true;  // outcome left 0: not the simulator's EpisodeStep
  EXPECT_EQ(h.stream.observe(&end), ExperienceStream::Joined::kBroken);
  EXPECT_EQ(h.stream.counters().breaks, 1u);
  EXPECT_EQ(h.stream.counters().episodes, 0u);
}

TEST(ExperienceStream, test_full_chunk_waits_for_the_next_steps_value_as_bootstrap) {
  Harness h;
  h.stream.onPolicyAdopted({1, 0, 1000}, kLstm);
  h.run(0, 33, 0);  // steps 0..31 joined and held, step 32 waits for its outcome
  EXPECT_TRUE(h.sent.empty());
  const StepOutcome o = h.outcome(33);
  h.stream.observe(&o);  // step 32 joins: the 32 held steps leave with V(observation 32)
  ASSERT_EQ(h.sent.size(), 1u);
  const uavnav::rollout_chunk& c = h.sent[0].chunk;
  EXPECT_EQ(c.n, 32);
  EXPECT_EQ(c.end_reason, 0);
  EXPECT_FLOAT_EQ(c.bootstrap_value, 10.0f + 32.0f);
  EXPECT_EQ(c.lstm_h[0], 0.0f);  // the state before step 0
}

TEST(ExperienceStream, test_quota_stops_acting_flushes_once_and_a_larger_quota_resumes) {
  Harness h;
  h.stream.onPolicyAdopted({5, 2, 3}, kLstm);
  h.run(0, 3, 2);
  EXPECT_EQ(h.stream.quotaRemaining(), 0);
  const StepOutcome o3 = h.outcome(3);
  EXPECT_EQ(h.stream.observe(&o3), ExperienceStream::Joined::kContinues);
  EXPECT_FALSE(h.stream.mayAct());
  ASSERT_EQ(h.sent.size(), 1u);  // all three steps out at once, bootstrap unknown
  EXPECT_EQ(h.sent[0].chunk.n, 3);
  EXPECT_TRUE(std::isnan(h.sent[0].chunk.bootstrap_value));
  EXPECT_FALSE(h.stream.mayAct());
  EXPECT_EQ(h.sent.size(), 1u);

  uav_nav_lcm::AnnounceInfo other;  // another version's announce does not raise this one's quota
  other.session_id = 5;
  other.version = 3;
  other.quota = 50;
  h.stream.onAnnounce(other);
  EXPECT_FALSE(h.stream.mayAct());
  uav_nav_lcm::AnnounceInfo more = other;
  more.version = 2;
  more.quota = 5;
  h.stream.onAnnounce(more);
  EXPECT_EQ(h.stream.quotaRemaining(), 2);
  ASSERT_TRUE(h.stream.mayAct());
  h.stream.acted(h.record(3, 2, false));
  const StepOutcome o4 = h.outcome(4);
  EXPECT_EQ(h.stream.observe(&o4), ExperienceStream::Joined::kContinues);
  h.stream.flush();
  ASSERT_EQ(h.sent.size(), 2u);
  EXPECT_EQ(h.sent[1].chunk.first_step, 3);
  EXPECT_EQ(h.sent[1].chunk.memory_start, 0);
}

TEST(ExperienceStream, test_used_quota_is_reported_at_once_repeated_after_its_period_and_not_while_acting) {
  Harness h;
  h.stream.onPolicyAdopted({5, 2, 3}, kLstm);
  h.run(0, 3, 2);
  EXPECT_FALSE(h.stream.waiting().has_value());  // the last step still waits for its outcome
  EXPECT_TRUE(h.statuses.empty());
  const StepOutcome o3 = h.outcome(3);
  h.stream.observe(&o3);
  EXPECT_FALSE(h.stream.mayAct());
  ASSERT_EQ(h.statuses.size(), 1u);
  const auto& [m, session] = h.statuses[0];
  EXPECT_EQ(session, 5);
  EXPECT_EQ(m.producer_id, 100);
  EXPECT_EQ(m.run_id, 4242);
  EXPECT_EQ(m.policy_version, 2);
  EXPECT_EQ(m.quota, 3);
  EXPECT_EQ(m.steps, 3);
  ASSERT_EQ(h.sent.size(), 1u);
  EXPECT_EQ(m.last_sequence, h.sent[0].chunk.sequence);  // the chunk with those steps went first
  const auto t0 = uav_nav_lcm::StatusReporter::Clock::now();
  h.stream.reportStatus(t0);
  EXPECT_EQ(h.statuses.size(), 1u);
  h.stream.reportStatus(t0 + std::chrono::seconds(1));  // a lost status is sent again
  EXPECT_EQ(h.statuses.size(), 2u);
  uav_nav_lcm::AnnounceInfo more;
  more.session_id = 5;
  more.version = 2;
  more.quota = 5;
  h.stream.onAnnounce(more);  // topped up: acting again, nothing to report
  EXPECT_FALSE(h.stream.waiting().has_value());
  h.stream.reportStatus(t0 + std::chrono::seconds(5));
  EXPECT_EQ(h.statuses.size(), 2u);
  EXPECT_EQ(h.stream.statusesSent(), 2);
}

TEST(ExperienceStream, test_new_version_mid_episode_continues_it_with_memory_start_and_new_session) {
  Harness h;
  h.stream.onPolicyAdopted({5, 2, 3}, kLstm);
  h.run(0, 3, 2);
  const StepOutcome o3 = h.outcome(3);
  h.stream.observe(&o3);
  EXPECT_FALSE(h.stream.mayAct());
  h.stream.onPolicyAdopted({6, 3, 100}, kLstm);  // a new trainer session, version 3
  ASSERT_TRUE(h.stream.mayAct());
  // The node reset its memory at the swap: the record says so.
  EXPECT_FALSE(h.stream.needsMemoryReset(EpisodeInfo{h.episode_id, 3, false}));
  h.stream.acted(h.record(3, 3, true));
  const StepOutcome o4 = h.outcome(4);
  h.stream.observe(&o4);
  h.stream.acted(h.record(4, 3, false));
  StepOutcome end = h.outcome(5);
  end.terminated = true;
  end.outcome = kCrashedPress;
  h.stream.observe(&end);
  ASSERT_EQ(h.sent.size(), 2u);
  EXPECT_EQ(h.sent[0].session_id, 5);
  EXPECT_EQ(h.sent[0].chunk.policy_version, 2);
  const uavnav::rollout_chunk& c = h.sent[1].chunk;
  EXPECT_EQ(h.sent[1].session_id, 6);
  EXPECT_EQ(c.policy_version, 3);
  EXPECT_EQ(c.episode_id, h.sent[0].chunk.episode_id);  // the same episode goes on
  EXPECT_EQ(c.first_step, 3);
  EXPECT_EQ(c.memory_start, 3);
  EXPECT_EQ(c.lstm_h[0], 3.0f);  // as recorded by the node before the step
  EXPECT_EQ(c.sequence, h.sent[0].chunk.sequence + 1);
}

TEST(ExperienceStream, test_missing_outcome_abandons_the_episode_and_restarts_with_fresh_memory) {
  Harness h;
  h.stream.onPolicyAdopted({1, 0, 1000}, kLstm);
  h.run(0, 3, 0);
  // Observation 4 instead of 3: step 2's outcome never came.
  const StepOutcome skipped = h.outcome(4);
  EXPECT_EQ(h.stream.observe(&skipped), ExperienceStream::Joined::kBroken);
  ASSERT_EQ(h.sent.size(), 1u);  // steps 0 and 1 leave (bootstrap unknown), step 2 is dropped
  EXPECT_EQ(h.sent[0].chunk.n, 2);
  EXPECT_EQ(h.stream.counters().breaks, 1u);
  const EpisodeInfo at4{h.episode_id, 4, false};
  EXPECT_TRUE(h.stream.needsMemoryReset(at4));
  // Without fresh memory the step cannot begin a chunk: not streamed, no quota used.
  const int64_t quota = h.stream.quotaRemaining();
  h.stream.acted(h.record(4, 0, false));
  EXPECT_EQ(h.stream.quotaRemaining(), quota);
  EXPECT_EQ(h.stream.counters().breaks, 2u);
  // With fresh memory it begins a new stream episode at its step 0.
  h.stream.acted(h.record(4, 0, true));
  EXPECT_EQ(h.stream.quotaRemaining(), quota - 1);
  StepOutcome end = h.outcome(5);
  end.terminated = true;
  end.outcome = kCrashedPress;
  EXPECT_EQ(h.stream.observe(&end), ExperienceStream::Joined::kEnded);
  ASSERT_EQ(h.sent.size(), 2u);
  EXPECT_NE(h.sent[1].chunk.episode_id, h.sent[0].chunk.episode_id);
  EXPECT_EQ(h.sent[1].chunk.first_step, 0);
  EXPECT_EQ(h.sent[1].chunk.memory_start, 0);
  EXPECT_EQ(obsAt(h.sent[1].chunk, 0, 0), 4000.0f);
}

TEST(ExperienceStream, test_nothing_is_acted_before_an_announced_version_flies) {
  Harness h;
  EXPECT_FALSE(h.stream.hasPolicy());
  EXPECT_FALSE(h.stream.mayAct());
  EXPECT_EQ(h.stream.observe(nullptr), ExperienceStream::Joined::kNothing);
  EXPECT_THROW(h.stream.acted(h.record(0, 0, true)), std::logic_error);
  h.stream.onPolicyAdopted({1, 0, 10}, kLstm);
  EXPECT_TRUE(h.stream.mayAct());
  EXPECT_THROW(h.stream.onPolicyAdopted({1, 1, 10}, 0), std::invalid_argument);
}

// ---- loadAnnouncedWeights ----

std::vector<uint8_t> readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

uav_nav_lcm::AnnounceInfo announceOf(const std::string& path, int32_t version) {
  uav_nav_lcm::AnnounceInfo info;
  info.path = path;
  info.version = version;
  info.sha256 = uav_nav_lcm::sha256File(path);
  return info;
}

const std::string kDual = std::string(DMP_TEST_DATA_DIR) + "/dual_gate.uavw";
const std::string kMlp = std::string(DMP_TEST_DATA_DIR) + "/mlp.uavw";

TEST(LoadAnnouncedWeights, test_accepts_the_announced_file) {
  const int32_t version = static_cast<int32_t>(WeightFile::load(kDual).config().policy_version);
  const WeightFile wf = loadAnnouncedWeights(announceOf(kDual, version), kLstm);
  EXPECT_EQ(wf.config().lstm_hidden, kLstm);
}

TEST(LoadAnnouncedWeights, test_refuses_sha256_version_lstm_size_and_missing_file_with_the_reason) {
  const int32_t version = static_cast<int32_t>(WeightFile::load(kDual).config().policy_version);
  auto expectRefusal = [](const uav_nav_lcm::AnnounceInfo& info, int lstm, const std::string& needle) {
    try {
      loadAnnouncedWeights(info, lstm);
      ADD_FAILURE() << "accepted; expected a refusal naming '" << needle << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  uav_nav_lcm::AnnounceInfo bad_hash = announceOf(kDual, version);
  bad_hash.sha256[0] ^= 1;
  expectRefusal(bad_hash, kLstm, "differs from the announced");
  expectRefusal(announceOf(kDual, version + 1), kLstm, "policy version");
  expectRefusal(announceOf(kMlp, static_cast<int32_t>(WeightFile::load(kMlp).config().policy_version)), kLstm,
                "LSTM size 0");
  uav_nav_lcm::AnnounceInfo missing = announceOf(kDual, version);
  missing.path = "/nonexistent/policy.uavw";
  expectRefusal(missing, kLstm, "cannot open");

  // A file whose bytes match the announced hash but fail the loader's own checks.
  const std::string corrupt = ::testing::TempDir() + "corrupt_announced.uavw";
  std::vector<uint8_t> bytes = readAll(kDual);
  bytes[bytes.size() / 2] ^= 0x40;
  std::ofstream(corrupt, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                 static_cast<std::streamsize>(bytes.size()));
  expectRefusal(announceOf(corrupt, version), kLstm, "sha256");
  std::remove(corrupt.c_str());
}

}  // namespace
}  // namespace node
}  // namespace dual_memory_policy

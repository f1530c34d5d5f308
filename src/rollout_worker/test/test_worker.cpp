// RolloutWorker without sockets: its chunks go to a recorder, announces are made by hand with
// the weight files exported by ppo_trainer (fresh init, versions 0 and 1).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/sampler.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "uav_nav_lcm/envelope.hpp"
#include "worker.hpp"

namespace {

namespace dmp = dual_memory_policy;
using rollout_worker::AnnounceOutcome;
using rollout_worker::RolloutWorker;
using rollout_worker::WorkerParams;
using uav_nav_lcm::AnnounceInfo;
using uav_nav_lcm::EndReason;

std::string weights(const std::string& variant, int version) {
  return std::string(RW_TEST_DATA_DIR) + "/" + variant + "_v" + std::to_string(version) + ".uavw";
}

AnnounceInfo announce(const std::string& variant, int version, int quota, int64_t session = 7) {
  AnnounceInfo a;
  a.session_id = session;
  a.version = version;
  a.path = weights(variant, version);
  a.sha256 = uav_nav_lcm::sha256File(a.path);
  a.quota = quota;
  return a;
}

WorkerParams smallParams(int envs = 3, uint32_t t_max = 600) {
  WorkerParams p;
  p.num_envs = envs;
  p.layouts = {0, 1};
  p.seed = 5;
  p.sim.reward.t_max_steps = t_max;
  return p;
}

struct Recorder {
  std::vector<uavnav::rollout_chunk> chunks;
  RolloutWorker::Sink sink() {
    return [this](const uavnav::rollout_chunk& c) { chunks.push_back(c); };
  }
  int64_t steps() const {
    int64_t n = 0;
    for (const auto& c : chunks) n += c.n;
    return n;
  }
};

const float* obsRow(const uavnav::rollout_chunk& c, int row) {
  return reinterpret_cast<const float*>(c.obs.data()) + static_cast<size_t>(row) * dmp::kObsDim;
}

// Chunks of one episode in order.
std::map<int64_t, std::vector<uavnav::rollout_chunk>> byEpisode(const std::vector<uavnav::rollout_chunk>& chunks) {
  std::map<int64_t, std::vector<uavnav::rollout_chunk>> out;
  for (const auto& c : chunks) out[c.episode_id].push_back(c);
  return out;
}

// Replays an episode's chunks from a fresh one-stream policy, restarting its memory at each
// chunk's memory_start, and returns the largest |log-prob| and |value| differences and the
// largest |LSTM state before the chunk - recorded state|.
struct ReplayDiff {
  double log_prob = 0.0, value = 0.0, lstm = 0.0;
  int steps = 0;
};

ReplayDiff replay(const std::vector<uavnav::rollout_chunk>& chunks, const std::map<int, std::string>& files) {
  ReplayDiff d;
  std::map<int, std::unique_ptr<dmp::Policy>> policies;
  for (const auto& [version, path] : files) policies[version] = std::make_unique<dmp::Policy>(dmp::WeightFile::load(path));
  dmp::Policy* current = nullptr;
  int memory_start = -1;
  for (const auto& c : chunks) {
    dmp::Policy* p = policies.at(c.policy_version).get();
    if (p != current || c.memory_start != memory_start) {
      EXPECT_EQ(c.memory_start, c.first_step) << "memory restarts only at a chunk boundary";
      p->reset();
      current = p;
      memory_start = c.memory_start;
    }
    for (int k = 0; k < c.lstm_dim; ++k) {
      d.lstm = std::max(d.lstm, static_cast<double>(std::abs(p->lstmHidden()(k) - c.lstm_h[static_cast<size_t>(k)])));
      d.lstm = std::max(d.lstm, static_cast<double>(std::abs(p->lstmCell()(k) - c.lstm_c[static_cast<size_t>(k)])));
    }
    for (int t = 0; t < c.n; ++t) {
      const dmp::PolicyOutput o = p->step(obsRow(c, t));
      dmp::Action u;
      for (int j = 0; j < 4; ++j) u[static_cast<size_t>(j)] = c.u[static_cast<size_t>(t)][static_cast<size_t>(j)];
      const float lp = dmp::gaussianLogProb(u, o.mean, o.log_std);
      d.log_prob = std::max(d.log_prob, static_cast<double>(std::abs(lp - c.log_prob[static_cast<size_t>(t)])));
      d.value = std::max(d.value, static_cast<double>(std::abs(o.value - c.value[static_cast<size_t>(t)])));
      ++d.steps;
    }
  }
  return d;
}

TEST(RolloutWorker, test_without_an_announce_it_takes_no_step) {
  Recorder rec;
  RolloutWorker w(smallParams(), rec.sink(), 11);
  EXPECT_FALSE(w.canStep());
  EXPECT_EQ(w.tick(), 0);
  EXPECT_TRUE(rec.chunks.empty());
  EXPECT_EQ(w.quotaRemaining(), 0);
}

TEST(RolloutWorker, test_file_whose_sha256_differs_from_the_announce_is_refused) {
  Recorder rec;
  RolloutWorker w(smallParams(), rec.sink(), 11);
  AnnounceInfo a = announce("dual", 0, 100);
  a.sha256[0] ^= 0x01;
  std::string error;
  EXPECT_EQ(w.onAnnounce(a, &error), AnnounceOutcome::kRefused);
  EXPECT_NE(error.find("SHA-256"), std::string::npos) << error;
  EXPECT_FALSE(w.canStep());
  EXPECT_EQ(w.stats().refusals, 1);
  // The same version announced again (now with the right hash) is retried and adopted.
  EXPECT_EQ(w.onAnnounce(announce("dual", 0, 100)), AnnounceOutcome::kAdopted);
  EXPECT_TRUE(w.canStep());
}

TEST(RolloutWorker, test_file_of_another_version_or_action_limits_is_refused) {
  Recorder rec;
  RolloutWorker w(smallParams(), rec.sink(), 11);
  AnnounceInfo a = announce("dual", 1, 100);
  a.version = 2;  // the file says 1
  std::string error;
  EXPECT_EQ(w.onAnnounce(a, &error), AnnounceOutcome::kRefused);
  EXPECT_NE(error.find("policy version 1"), std::string::npos) << error;

  WorkerParams p = smallParams();
  p.sim.controller.action_vx_max_mps = 2.0;
  RolloutWorker w2(p, rec.sink(), 12);
  EXPECT_EQ(w2.onAnnounce(announce("dual", 0, 100), &error), AnnounceOutcome::kRefused);
  EXPECT_NE(error.find("action limit 0"), std::string::npos) << error;

  AnnounceInfo missing = announce("dual", 0, 100);
  missing.path = "/nonexistent/policy.uavw";
  EXPECT_EQ(w2.onAnnounce(missing, &error), AnnounceOutcome::kRefused);
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

TEST(RolloutWorker, test_quota_is_used_up_to_within_one_tick_then_every_step_is_sent) {
  Recorder rec;
  RolloutWorker w(smallParams(4), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("dual", 0, 101)), AnnounceOutcome::kAdopted);
  int ticks = 0;
  while (w.canStep()) {
    w.tick();
    ASSERT_LT(++ticks, 1000);
  }
  EXPECT_GE(w.stats().steps, 101);
  EXPECT_LT(w.stats().steps, 101 + 4);
  EXPECT_EQ(w.tick(), 0);
  // Nothing is held back once the quota is used up.
  EXPECT_EQ(rec.steps(), w.stats().steps);
  for (const auto& c : rec.chunks) EXPECT_EQ(c.policy_version, 0);
  // The same version again with a larger quota: no reload, stepping goes on.
  EXPECT_EQ(w.onAnnounce(announce("dual", 0, 150)), AnnounceOutcome::kIgnored);
  EXPECT_TRUE(w.canStep());
  while (w.canStep()) w.tick();
  EXPECT_GE(w.stats().steps, 150);
  EXPECT_EQ(w.stats().adoptions, 1);
  EXPECT_EQ(rec.steps(), w.stats().steps);
}

TEST(RolloutWorker, test_waiting_reports_the_used_quota_its_sent_steps_and_last_sequence) {
  Recorder rec;
  RolloutWorker w(smallParams(4), rec.sink(), 11);
  EXPECT_FALSE(w.waiting().has_value());  // no policy yet: nothing to report
  ASSERT_EQ(w.onAnnounce(announce("dual", 0, 101, 9)), AnnounceOutcome::kAdopted);
  EXPECT_FALSE(w.waiting().has_value());
  while (w.canStep()) w.tick();
  const auto wait = w.waiting();
  ASSERT_TRUE(wait.has_value());
  EXPECT_EQ(wait->session_id, 9);
  EXPECT_EQ(wait->version, 0);
  EXPECT_EQ(wait->quota, 101);
  EXPECT_EQ(wait->steps, w.stats().steps);
  EXPECT_EQ(wait->steps, rec.steps());  // every step it reports was handed to the sink
  ASSERT_FALSE(rec.chunks.empty());
  EXPECT_EQ(wait->last_sequence, rec.chunks.back().sequence);
  // Topped up: it steps again and reports nothing until the larger quota is used too.
  EXPECT_EQ(w.onAnnounce(announce("dual", 0, 150, 9)), AnnounceOutcome::kIgnored);
  EXPECT_FALSE(w.waiting().has_value());
  while (w.canStep()) w.tick();
  ASSERT_TRUE(w.waiting().has_value());
  EXPECT_EQ(w.waiting()->quota, 150);
  EXPECT_EQ(w.waiting()->steps, rec.steps());
}

TEST(RolloutWorker, test_chunks_replay_exactly_through_a_fresh_one_stream_policy) {
  Recorder rec;
  RolloutWorker w(smallParams(3, 50), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("dual", 0, 400)), AnnounceOutcome::kAdopted);
  while (w.canStep()) w.tick();
  const auto episodes = byEpisode(rec.chunks);
  ASSERT_GE(episodes.size(), 3u);
  int steps = 0;
  for (const auto& [id, chunks] : episodes) {
    EXPECT_EQ(chunks.front().first_step, 0);
    const ReplayDiff d = replay(chunks, {{0, weights("dual", 0)}});
    EXPECT_LT(d.log_prob, 1e-4) << "episode " << id;
    EXPECT_LT(d.value, 1e-4) << "episode " << id;
    EXPECT_LT(d.lstm, 1e-5) << "episode " << id;
    steps += d.steps;
  }
  EXPECT_EQ(steps, w.stats().steps);
}

TEST(RolloutWorker, test_episode_ends_carry_reason_flags_and_bootstrap) {
  Recorder rec;
  RolloutWorker w(smallParams(3, 20), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("dual", 0, 300)), AnnounceOutcome::kAdopted);
  while (w.canStep()) w.tick();
  int ended = 0;
  for (const auto& [id, chunks] : byEpisode(rec.chunks)) {
    const auto& last = chunks.back();
    if (last.end_reason == static_cast<int8_t>(EndReason::kNone)) continue;
    ++ended;
    const size_t k = static_cast<size_t>(last.n - 1);
    if (last.end_reason == static_cast<int8_t>(EndReason::kTimeLimit)) {
      EXPECT_EQ(last.first_step + last.n, 20) << "episode " << id;
      EXPECT_TRUE(last.truncated[k]);
      EXPECT_FALSE(last.terminated[k]);
      EXPECT_TRUE(std::isfinite(last.bootstrap_value));
    } else {
      EXPECT_TRUE(last.terminated[k]) << "episode " << id;
      EXPECT_EQ(last.bootstrap_value, 0.0f);
    }
    // Every step before the last goes on.
    for (const auto& c : chunks) {
      for (int t = 0; t < c.n; ++t) {
        if (&c == &last && t == c.n - 1) continue;
        EXPECT_FALSE(c.terminated[static_cast<size_t>(t)] || c.truncated[static_cast<size_t>(t)]);
      }
    }
  }
  EXPECT_GE(ended, 3);
  EXPECT_EQ(ended, w.stats().episodes);
  EXPECT_EQ(w.stats().goals + w.stats().crashes + w.stats().out_of_bounds + w.stats().time_limits, ended);
}

TEST(RolloutWorker, test_swap_continues_episodes_with_fresh_memory_under_the_new_version) {
  Recorder rec;
  RolloutWorker w(smallParams(2), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("dual", 0, 40)), AnnounceOutcome::kAdopted);
  while (w.canStep()) w.tick();
  const size_t before = rec.chunks.size();
  ASSERT_EQ(w.onAnnounce(announce("dual", 1, 40)), AnnounceOutcome::kAdopted);
  EXPECT_EQ(w.policyVersion(), 1);
  while (w.canStep()) w.tick();
  ASSERT_GT(rec.chunks.size(), before);
  std::set<int64_t> old_episodes;
  for (size_t i = 0; i < before; ++i) old_episodes.insert(rec.chunks[i].episode_id);
  int continued = 0;
  for (size_t i = before; i < rec.chunks.size(); ++i) {
    const auto& c = rec.chunks[i];
    EXPECT_EQ(c.policy_version, 1);
    if (old_episodes.count(c.episode_id) != 0 && c.first_step > 0) {
      ++continued;
      EXPECT_EQ(c.memory_start, 20) << "memory restarts at the swap (20 steps per env per version)";
      if (c.first_step == c.memory_start) {
        for (float h : c.lstm_h) EXPECT_EQ(h, 0.0f);
      }
    }
  }
  EXPECT_GE(continued, 1);
  for (const auto& [id, chunks] : byEpisode(rec.chunks)) {
    const ReplayDiff d = replay(chunks, {{0, weights("dual", 0)}, {1, weights("dual", 1)}});
    EXPECT_LT(d.log_prob, 1e-4) << "episode " << id;
    EXPECT_LT(d.value, 1e-4) << "episode " << id;
  }
}

TEST(RolloutWorker, test_sequence_numbers_count_every_chunk_of_the_worker_once) {
  Recorder rec;
  RolloutWorker w(smallParams(3, 30), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("lstm", 0, 200)), AnnounceOutcome::kAdopted);
  while (w.canStep()) w.tick();
  ASSERT_FALSE(rec.chunks.empty());
  for (size_t i = 0; i < rec.chunks.size(); ++i) {
    EXPECT_EQ(rec.chunks[i].sequence, static_cast<int64_t>(i));
    EXPECT_EQ(rec.chunks[i].producer_id, 1);
    EXPECT_EQ(rec.chunks[i].run_id, 11);
    EXPECT_EQ(rec.chunks[i].lstm_dim, 128);
  }
  EXPECT_EQ(w.stats().chunks, static_cast<int64_t>(rec.chunks.size()));
}

TEST(RolloutWorker, test_finish_ends_every_episode_in_flight) {
  Recorder rec;
  RolloutWorker w(smallParams(3), rec.sink(), 11);
  ASSERT_EQ(w.onAnnounce(announce("mlp", 0, 1000)), AnnounceOutcome::kAdopted);
  for (int i = 0; i < 45; ++i) w.tick();  // quota left: steps are held in the writers
  w.finish();
  EXPECT_EQ(rec.steps(), w.stats().steps);
  for (const auto& [id, chunks] : byEpisode(rec.chunks)) {
    EXPECT_NE(chunks.back().end_reason, static_cast<int8_t>(EndReason::kNone)) << "episode " << id;
  }
  EXPECT_GE(w.stats().producer_ends, 1);
  EXPECT_LE(w.stats().producer_ends, 3);
}

TEST(RolloutWorker, test_same_seed_gives_identical_chunks_and_another_producer_id_does_not) {
  auto run = [](int64_t producer_id) {
    Recorder rec;
    WorkerParams p = smallParams(2, 40);
    p.producer_id = producer_id;
    RolloutWorker w(p, rec.sink(), 11);
    EXPECT_EQ(w.onAnnounce(announce("dual", 0, 120)), AnnounceOutcome::kAdopted);
    while (w.canStep()) w.tick();
    return rec.chunks;
  };
  const auto a = run(1), b = run(1), c = run(2);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].obs, b[i].obs);
    EXPECT_EQ(a[i].u, b[i].u);
    EXPECT_EQ(a[i].reward, b[i].reward);
  }
  ASSERT_FALSE(c.empty());
  EXPECT_NE(a[0].u, c[0].u);
}

}  // namespace

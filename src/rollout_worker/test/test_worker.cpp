// RolloutWorker without sockets: its chunks go to a recorder, announces are made by hand with
// the weight files exported by ppo_trainer (fresh init, versions 0 and 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "dual_memory_policy/policy.hpp"
#include "dual_memory_policy/sampler.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "episodes_csv.hpp"
#include "uav_nav_lcm/envelope.hpp"
#include "uav_sim/layout.hpp"
#include "worker.hpp"

namespace {

namespace dmp = dual_memory_policy;
using rollout_worker::AnnounceOutcome;
using rollout_worker::EpisodeRow;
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

// Replays an episode's chunks through one-stream policies, one per version: the memory restarts
// at each chunk's memory_start, and where the version changes without that the new version's
// policy takes the memory over (continueFrom, as the worker does at a swap). Returns the
// largest |log-prob| and |value| differences and the largest |LSTM state before the chunk -
// recorded state|.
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
    if (c.memory_start != memory_start) {
      EXPECT_EQ(c.memory_start, c.first_step) << "memory restarts only at a chunk boundary";
      p->reset();
      memory_start = c.memory_start;
    } else if (p != current) {
      EXPECT_TRUE(p->continueFrom(*current));
    }
    current = p;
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

TEST(RolloutWorker, test_curriculum_goal_radius_and_mover_speed_apply_from_the_next_episode) {
  Recorder rec;
  RolloutWorker w(smallParams(2), rec.sink(), 1);
  AnnounceInfo a = announce("dual", 0, 100);
  a.mover_speed_mps = 0.25;
  ASSERT_EQ(w.onAnnounce(a), AnnounceOutcome::kAdopted);
  for (int i = 0; i < 2; ++i) {
    EXPECT_DOUBLE_EQ(w.env(i).nextEpisodeWorldParams().moving_obstacle_speed_mps, 0.25);
    EXPECT_DOUBLE_EQ(w.env(i).config().world.moving_obstacle_speed_mps, 1.0);  // the running episode's
  }
  a = announce("dual", 1, 100);  // negative (the default): the configured speed again
  ASSERT_EQ(w.onAnnounce(a), AnnounceOutcome::kAdopted);
  EXPECT_DOUBLE_EQ(w.env(0).nextEpisodeWorldParams().moving_obstacle_speed_mps, 1.0);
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

TEST(RolloutWorker, test_swap_continues_episodes_and_their_memory_under_the_new_version) {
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
      // 20 steps per env per version: the chunk after the swap starts at 20, its memory at 0,
      // and it carries the LSTM state the old weights left (not a reset one).
      EXPECT_EQ(c.memory_start, 0) << "no memory reset at the swap";
      if (c.first_step == 20) {
        float norm = 0.0f;
        for (float h : c.lstm_h) norm += h * h;
        EXPECT_GT(norm, 0.0f);
      }
    }
  }
  EXPECT_GE(continued, 1);
  for (const auto& [id, chunks] : byEpisode(rec.chunks)) {
    const ReplayDiff d = replay(chunks, {{0, weights("dual", 0)}, {1, weights("dual", 1)}});
    EXPECT_LT(d.log_prob, 1e-4) << "episode " << id;
    EXPECT_LT(d.value, 1e-4) << "episode " << id;
    EXPECT_LT(d.lstm, 1e-5) << "episode " << id;
  }
}

// Many swaps a few steps apart among crashing, truncated and continuing episodes: each swap's
// context reaches back over several earlier versions, the value pass for a truncated episode's
// bootstrap at a quota end leaves the memory of the envs that go on untouched, and every
// episode replays exactly with its memory carried across the swaps.
TEST(RolloutWorker, test_episodes_replay_exactly_across_many_swaps_and_value_passes) {
  Recorder rec;
  RolloutWorker w(smallParams(3, 30), rec.sink(), 11);
  for (int v = 0; v < 24; ++v) {
    // The two exported files alternate, one session each (the file's version is the checked one).
    const int file_version = v % 2;
    ASSERT_EQ(w.onAnnounce(announce("dual", file_version, 3 * 7 + v % 5, 7 + v)), AnnounceOutcome::kAdopted)
        << "announce " << v;
    while (w.canStep()) w.tick();
  }
  int crossing = 0;
  for (const auto& [id, chunks] : byEpisode(rec.chunks)) {
    for (size_t i = 1; i < chunks.size(); ++i) {
      crossing += chunks[i].policy_version != chunks[i - 1].policy_version && chunks[i].memory_start == 0;
    }
    const ReplayDiff d = replay(chunks, {{0, weights("dual", 0)}, {1, weights("dual", 1)}});
    EXPECT_LT(d.log_prob, 1e-4) << "episode " << id;
    EXPECT_LT(d.value, 1e-4) << "episode " << id;
    EXPECT_LT(d.lstm, 1e-5) << "episode " << id;
  }
  EXPECT_GE(crossing, 20);
  EXPECT_GE(w.stats().time_limits, 3);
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

// A fixed list of episodes flown deterministically, as `make eval` runs it.
WorkerParams evalParams(int envs, int64_t episodes, uint32_t t_max = 60) {
  WorkerParams p = smallParams(envs, t_max);
  p.layouts = {0, 7, 101};
  p.seed = 300;
  p.episodes = episodes;
  p.deterministic = true;
  return p;
}

struct Evaluated {
  std::vector<EpisodeRow> rows;
  std::vector<uavnav::rollout_chunk> chunks;
  rollout_worker::WorkerStats stats;
  bool flown = false;
};

Evaluated evaluate(const WorkerParams& p, const std::string& variant = "dual") {
  Evaluated out;
  Recorder rec;
  RolloutWorker w(p, rec.sink(), 11, [&out](const EpisodeRow& r) { out.rows.push_back(r); });
  EXPECT_EQ(w.onAnnounce(announce(variant, 0, 1 << 30)), AnnounceOutcome::kAdopted);
  for (int ticks = 0; !w.allEpisodesFlown() && ticks < 100000; ++ticks) w.tick();
  out.flown = w.allEpisodesFlown();
  w.finish();
  out.chunks = rec.chunks;
  out.stats = w.stats();
  return out;
}

TEST(RolloutWorker, test_a_fixed_episode_list_is_flown_once_each_and_reported_per_episode) {
  const Evaluated e = evaluate(evalParams(2, 5));
  ASSERT_TRUE(e.flown);
  ASSERT_EQ(e.rows.size(), 5u);
  std::set<int64_t> ids;
  int64_t collisions = 0;
  std::array<int64_t, uav_sim::kNumEpisodeOutcomes> outcomes{};
  for (const EpisodeRow& r : e.rows) {
    ids.insert(r.episode_id);
    const int layouts[] = {0, 7, 101};
    EXPECT_EQ(r.summary.layout_id, layouts[r.episode_id % 3]) << "episode " << r.episode_id;
    EXPECT_EQ(r.summary.seed, 300u + static_cast<uint64_t>(r.episode_id));
    EXPECT_NE(r.summary.outcome, uav_sim::EpisodeOutcome::kNone);
    EXPECT_GE(r.summary.steps, 1u);
    EXPECT_LE(r.summary.steps, 60u);
    collisions += r.summary.collisions;
    ++outcomes[static_cast<size_t>(r.summary.outcome)];
  }
  EXPECT_EQ(ids, (std::set<int64_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(e.stats.finished, 5);
  EXPECT_EQ(e.stats.episodes, 5);  // no producer end: every episode ran to its own end
  EXPECT_EQ(e.stats.collisions, collisions);
  EXPECT_EQ(e.stats.outcomes, outcomes);
}

TEST(RolloutWorker, test_the_episode_ending_chunk_carries_the_rows_outcome_end_position_layout_and_movers) {
  WorkerParams p = evalParams(3, 4);  // layouts 0, 7, 101, 0: static, dynamic, unseen dynamic
  p.sim.world.moving_obstacle_count = 4;  // not the default 6
  const Evaluated e = evaluate(p);
  ASSERT_EQ(e.rows.size(), 4u);
  const auto episodes = byEpisode(e.chunks);
  std::set<int> movers_seen;
  for (const EpisodeRow& r : e.rows) {
    const auto it = episodes.find(r.episode_id);
    ASSERT_NE(it, episodes.end());
    const uavnav::rollout_chunk& last = it->second.back();
    EXPECT_EQ(last.end_outcome, static_cast<int8_t>(r.summary.outcome));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(last.end_position[k], static_cast<float>(r.summary.end_m[k]));
    EXPECT_EQ(last.end_layout, r.summary.layout_id);
    EXPECT_EQ(last.end_movers, uav_sim::isDynamicLayout(r.summary.layout_id) ? 4 : 0) << "layout " << r.summary.layout_id;
    movers_seen.insert(last.end_movers);
    for (auto c = it->second.begin(); c + 1 != it->second.end(); ++c) {
      EXPECT_EQ(c->end_layout, 0);
      EXPECT_EQ(c->end_movers, 0);
    }
    int steps = 0;
    float reward = 0.0f;
    for (const auto& c : it->second) {
      steps += c.n;
      for (const float x : c.reward) reward += x;
    }
    EXPECT_EQ(steps, static_cast<int>(r.summary.steps));
    EXPECT_NEAR(reward, r.summary.reward.total(), 1e-3 * (1.0 + std::abs(reward)));
  }
  EXPECT_EQ(movers_seen, (std::set<int>{0, 4}));
}

TEST(RolloutWorker, test_evaluation_is_reproducible_and_any_env_count_flies_the_same_episodes) {
  auto byId = [](const Evaluated& e) {
    std::map<int64_t, std::string> out;
    for (const EpisodeRow& r : e.rows) out[r.episode_id] = rollout_worker::episodesCsvRow(r);
    return out;
  };
  const Evaluated a = evaluate(evalParams(3, 5)), b = evaluate(evalParams(3, 5)), one = evaluate(evalParams(1, 5));
  EXPECT_EQ(byId(a), byId(b));
  // Another env count flies the same (layout, seed) episodes; its numbers may differ in the last
  // digits (the batched products round differently per batch column).
  ASSERT_EQ(one.rows.size(), 5u);
  std::map<int64_t, std::pair<int, uint64_t>> episodes_a, episodes_one;
  for (const EpisodeRow& r : a.rows) episodes_a[r.episode_id] = {r.summary.layout_id, r.summary.seed};
  for (const EpisodeRow& r : one.rows) episodes_one[r.episode_id] = {r.summary.layout_id, r.summary.seed};
  EXPECT_EQ(episodes_a, episodes_one);
}

TEST(RolloutWorker, test_episodes_csv_row_has_a_value_per_column_and_efficiency_only_for_success) {
  EpisodeRow r;
  r.episode_id = 7;
  r.summary.layout_id = 101;
  r.summary.seed = 12;
  r.summary.outcome = uav_sim::EpisodeOutcome::kOutRoof;
  r.summary.start_m = Eigen::Vector3d(1.5, 0.0, 1.5);
  r.summary.goal_m = Eigen::Vector3d(28.5, 0.0, 1.5);
  r.summary.end_m = Eigen::Vector3d(3.25, -0.5, 5.01);
  r.summary.steps = 42;
  r.summary.reward.goal = -200.0;
  r.summary.path_length_m = 4.0;
  const std::string header = rollout_worker::episodesCsvHeader();
  const std::string row = rollout_worker::episodesCsvRow(r);
  EXPECT_EQ(std::count(header.begin(), header.end(), ','), std::count(row.begin(), row.end(), ','));
  EXPECT_EQ(row.rfind("7,101,12,out_roof,3.25,-0.5,5.01,42,-200,-200,", 0), 0u) << row;
  EXPECT_NE(row.find(",27,4,,0"), std::string::npos) << row;  // start-goal 27 m, path 4 m, no efficiency
  r.summary.outcome = uav_sim::EpisodeOutcome::kReachedGoal;
  r.summary.path_length_m = 30.0;
  EXPECT_NE(rollout_worker::episodesCsvRow(r).find(",27,30,0.9,0"), std::string::npos);
}

}  // namespace

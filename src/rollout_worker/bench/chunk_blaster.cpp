// Publishes signed rollout chunks of synthetic steps at a set rate, as a C++ producer does
// (ChunkWriter -> LcmChunkPublisher), for the trainer's LCM intake benchmark
// (bench/bench_fast_path.py). Episodes of `episode_steps` steps end with a time-limit
// truncation, so every chunk is valid for ppo_trainer's decoder.
//
//   chunk_blaster --key_file K --session_id S --chunks 2000 --steps_per_s 20000
//
// Prints `BLAST {"chunks": N, "steps": N, "seconds": T, "failures": N}` when done.
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "params.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"
#include "uav_nav_lcm/envelope.hpp"

int main(int argc, char** argv) {
  rollout_worker::FlatParams f;
  try {
    f = rollout_worker::parseFlags(argc - 1, argv + 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chunk_blaster: %s\n", e.what());
    return 2;
  }
  auto get = [&](const char* name, const std::string& def) {
    const auto it = f.find(name);
    return it == f.end() ? def : it->second;
  };
  const std::string url = get("lcm_url", uav_nav_lcm::kDefaultUrl);
  const std::string prefix = get("channel_prefix", uav_nav_lcm::kDefaultPrefix);
  const int64_t session = std::stoll(get("session_id", "0"));
  const int64_t producer = std::stoll(get("producer_id", "900"));
  const int64_t chunks = std::stoll(get("chunks", "1000"));
  const double steps_per_s = std::stod(get("steps_per_s", "0"));  // 0: as fast as possible
  const int steps_per_chunk = std::stoi(get("steps_per_chunk", "32"));
  const int episode_steps = std::stoi(get("episode_steps", "320"));
  const int lstm_dim = std::stoi(get("lstm_dim", "128"));
  uav_nav_lcm::Key key;
  try {
    key = uav_nav_lcm::readKeyFile(get("key_file", "config/lcm_hmac.key"));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "chunk_blaster: %s\n", e.what());
    return 2;
  }
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::fprintf(stderr, "chunk_blaster: cannot open LCM %s\n", url.c_str());
    return 1;
  }
  uav_nav_lcm::LcmChunkPublisher pub(&lc, key, uav_nav_lcm::rolloutChannel(prefix));
  pub.setSession(session);
  int64_t emitted = 0, sent_steps = 0;
  uav_nav_lcm::ChunkWriterConfig wc{producer, uav_nav_lcm::newRunId(), 369, lstm_dim, steps_per_chunk};
  uav_nav_lcm::ChunkWriter writer(wc, [&](const uavnav::rollout_chunk& c) {
    pub.publish(c);
    ++emitted;
    sent_steps += c.n;
  });

  std::mt19937 rng(1);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  std::vector<float> obs(369), h(static_cast<size_t>(lstm_dim), 0.1f), c(static_cast<size_t>(lstm_dim), -0.1f);
  for (auto& x : obs) x = uni(rng);
  uav_nav_lcm::StepRecord rec;
  rec.obs = obs.data();
  rec.lstm_h = h.data();
  rec.lstm_c = c.data();
  rec.log_prob = -3.0f;
  rec.reward = 0.5f;

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  int64_t steps = 0, episode = 0;
  writer.beginEpisode(episode);
  while (emitted < chunks) {
    const int t = writer.episodeStep();
    rec.value = static_cast<float>(t) * 0.01f;
    rec.truncated = t + 1 == episode_steps;
    obs[0] = static_cast<float>(t) / static_cast<float>(episode_steps);
    writer.addStep(rec);
    ++steps;
    if (rec.truncated) {
      writer.endEpisode(uav_nav_lcm::EndReason::kTimeLimit, 0.0f);
      writer.beginEpisode(++episode);
    }
    if (steps_per_s > 0) {
      const auto due = t0 + std::chrono::duration<double>(static_cast<double>(steps) / steps_per_s);
      std::this_thread::sleep_until(std::chrono::time_point_cast<Clock::duration>(due));
    }
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf("BLAST {\"chunks\": %lld, \"steps\": %lld, \"seconds\": %.4f, \"failures\": %lld}\n",
              static_cast<long long>(pub.published()), static_cast<long long>(sent_steps), seconds,
              static_cast<long long>(pub.failures()));
  return 0;
}

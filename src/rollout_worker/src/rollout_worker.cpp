// rollout_worker: the fast-path producer process. RolloutWorker (worker.hpp) on one thread,
// fed by the trainer's announces on <prefix>POLICY and streaming chunks on <prefix>ROLLOUT.
//
//   rollout_worker --config src/rollout_worker/config/rollout_worker.yaml --producer_id=2
//   rollout_worker --weights policy.uavw --max_steps=100000 --print_stats   (fixed weights)
//
// SIGINT/SIGTERM stop it cleanly: every episode in flight is ended (producer truncation) and
// sent before it exits. While its quota is used up it says so on <prefix>STATUS (liveness,
// docs/lcm_protocol.md) until the trainer announces more.
#include <atomic>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <random>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "dual_memory_policy/weight_file.hpp"
#include "params.hpp"
#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"
#include "uav_nav_lcm/envelope.hpp"
#include "uav_nav_lcm/producer_status.hpp"
#include "worker.hpp"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void printStatus(const rollout_worker::WorkerParams& p, const rollout_worker::RolloutWorker& w,
                 const uav_nav_lcm::LcmChunkPublisher& pub, int64_t dropped, int64_t statuses, double elapsed_s,
                 const char* what) {
  const auto& s = w.stats();
  std::fprintf(stderr,
               "[rollout_worker %lld] %s: version %d, %lld steps in %.1f s (%.0f steps/s), %lld episodes "
               "(%lld goal, %lld crash, %lld out, %lld time limit), mean return %.1f, chunks %lld sent %lld "
               "failed %lld dropped, %lld statuses, quota left %lld\n",
               static_cast<long long>(p.producer_id), what, w.policyVersion(), static_cast<long long>(s.steps),
               elapsed_s, elapsed_s > 0 ? static_cast<double>(s.steps) / elapsed_s : 0.0,
               static_cast<long long>(s.episodes), static_cast<long long>(s.goals), static_cast<long long>(s.crashes),
               static_cast<long long>(s.out_of_bounds), static_cast<long long>(s.time_limits),
               s.finished > 0 ? s.return_sum / static_cast<double>(s.finished) : 0.0,
               static_cast<long long>(pub.published()), static_cast<long long>(pub.failures()),
               static_cast<long long>(dropped), static_cast<long long>(statuses),
               static_cast<long long>(w.quotaRemaining()));
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::cout << rollout_worker::usage();
      return 0;
    }
  }
  rollout_worker::WorkerParams p;
  uav_nav_lcm::Key key;
  try {
    p = rollout_worker::loadParams(argc - 1, argv + 1);
    key = uav_nav_lcm::readKeyFile(p.key_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rollout_worker: %s\n", e.what());
    return 2;
  }
  lcm::LCM lc(p.lcm_url);
  if (!lc.good()) {
    std::fprintf(stderr, "rollout_worker: cannot open LCM %s\n", p.lcm_url.c_str());
    return 1;
  }
  uav_nav_lcm::LcmChunkPublisher publisher(&lc, key, uav_nav_lcm::rolloutChannel(p.channel_prefix));
  const int64_t run_id = uav_nav_lcm::newRunId();
  int64_t dropped = 0;  // by --drop_fraction
  std::mt19937_64 drop_rng(p.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(p.producer_id));
  std::bernoulli_distribution drop(p.drop_fraction);
  rollout_worker::RolloutWorker worker(p, [&](const uavnav::rollout_chunk& c) {
    if (p.drop_fraction > 0.0 && drop(drop_rng)) {
      ++dropped;  // its sequence number is used: the trainer sees a gap, as for a lost one
      return;
    }
    publisher.publish(c);
  }, run_id);
  uav_nav_lcm::SealedPublisher status_out(&lc, key, uav_nav_lcm::statusChannel(p.channel_prefix));
  uav_nav_lcm::StatusReporter reporter(p.producer_id, run_id, uav_nav_lcm::statusSink(&status_out));
  uav_nav_lcm::AnnounceReceiver receiver(key, uav_nav_lcm::policyChannel(p.channel_prefix), p.producer_id);

  const bool fixed = !p.weights.empty();
  if (fixed) {
    uav_nav_lcm::AnnounceInfo info;
    std::string error;
    try {
      info.version = static_cast<int32_t>(dual_memory_policy::WeightFile::load(p.weights).config().policy_version);
      info.sha256 = uav_nav_lcm::sha256File(p.weights);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "rollout_worker: %s\n", e.what());
      return 1;
    }
    info.session_id = p.session_id;
    info.path = p.weights;
    info.quota = p.quota > 0 && p.quota < INT32_MAX ? static_cast<int32_t>(p.quota) : INT32_MAX;
    if (worker.onAnnounce(info, &error) != rollout_worker::AnnounceOutcome::kAdopted) {
      std::fprintf(stderr, "rollout_worker: %s\n", error.c_str());
      return 1;
    }
    publisher.setSession(p.session_id);
  } else {
    receiver.subscribe(&lc);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  std::string layouts;
  for (int id : p.layouts) layouts += (layouts.empty() ? "" : ",") + std::to_string(id);
  std::fprintf(stderr,
               "[rollout_worker %lld] run %lld, %d envs, layouts [%s], seed %llu; LCM %s, chunks on %s, %s\n",
               static_cast<long long>(p.producer_id), static_cast<long long>(run_id), p.num_envs, layouts.c_str(),
               static_cast<unsigned long long>(p.seed), p.lcm_url.c_str(),
               uav_nav_lcm::rolloutChannel(p.channel_prefix).c_str(),
               fixed ? ("fixed weights " + p.weights).c_str()
                     : ("waiting for announces on " + uav_nav_lcm::policyChannel(p.channel_prefix)).c_str());

  const auto t0 = Clock::now();
  auto last_status = t0;
  int64_t accepted_seen = 0;
  while (!g_stop.load()) {
    if (p.max_steps > 0 && worker.stats().steps >= p.max_steps) break;
    if (p.duration_s > 0 && since(t0) >= p.duration_s) break;
    if (fixed && !worker.canStep()) break;
    if (!fixed) {
      // Drain everything queued (other workers' chunks share the group) so no announce waits.
      while (lc.handleTimeout(0) > 0) {
      }
      const int64_t accepted = receiver.counters().accepted;
      if (accepted != accepted_seen) {
        accepted_seen = accepted;
        const auto info = receiver.latest();
        std::string error;
        switch (worker.onAnnounce(*info, &error)) {
          case rollout_worker::AnnounceOutcome::kAdopted:
            publisher.setSession(info->session_id);
            std::fprintf(stderr, "[rollout_worker %lld] policy version %d (quota %d, session %lld)\n",
                         static_cast<long long>(p.producer_id), info->version, info->quota,
                         static_cast<long long>(info->session_id));
            break;
          case rollout_worker::AnnounceOutcome::kRefused:
            std::fprintf(stderr, "[rollout_worker %lld] refused version %d: %s\n",
                         static_cast<long long>(p.producer_id), info->version, error.c_str());
            break;
          case rollout_worker::AnnounceOutcome::kIgnored:
            break;
        }
      }
    }
    if (worker.canStep()) {
      reporter.stepping();
      worker.tick();
    } else if (!fixed) {
      // Quota used up: say so (again each period) until the trainer announces more.
      if (const auto wait = worker.waiting()) reporter.waiting(*wait);
      lc.handleTimeout(20);  // wait for the next announce
    }
    if (p.status_period_s > 0 && std::chrono::duration<double>(Clock::now() - last_status).count() >= p.status_period_s) {
      last_status = Clock::now();
      printStatus(p, worker, publisher, dropped, reporter.sent(), since(t0), "status");
    }
  }
  const double elapsed_s = since(t0);
  const int64_t steps = worker.stats().steps;
  worker.finish();
  printStatus(p, worker, publisher, dropped, reporter.sent(), elapsed_s, "done");
  if (p.print_stats) {
    const auto& s = worker.stats();
    std::printf(
        "STATS {\"producer_id\": %lld, \"envs\": %d, \"steps\": %lld, \"seconds\": %.4f, \"steps_per_s\": %.2f, "
        "\"episodes\": %lld, \"goals\": %lld, \"crashes\": %lld, \"out_of_bounds\": %lld, \"time_limits\": %lld, "
        "\"finished\": %lld, \"mean_return\": %.4f, \"chunks\": %lld, \"publish_failures\": %lld, \"dropped\": %lld, "
        "\"statuses\": %lld, \"adoptions\": %lld, \"refusals\": %lld}\n",
        static_cast<long long>(p.producer_id), p.num_envs, static_cast<long long>(steps), elapsed_s,
        elapsed_s > 0 ? static_cast<double>(steps) / elapsed_s : 0.0, static_cast<long long>(s.episodes),
        static_cast<long long>(s.goals), static_cast<long long>(s.crashes), static_cast<long long>(s.out_of_bounds),
        static_cast<long long>(s.time_limits), static_cast<long long>(s.finished), s.finished > 0 ? s.return_sum / static_cast<double>(s.finished) : 0.0,
        static_cast<long long>(s.chunks), static_cast<long long>(publisher.failures()),
        static_cast<long long>(dropped), static_cast<long long>(reporter.sent()),
        static_cast<long long>(s.adoptions), static_cast<long long>(s.refusals));
    std::fflush(stdout);
  }
  return 0;
}

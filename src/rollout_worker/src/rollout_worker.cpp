// rollout_worker: the fast-path producer process. RolloutWorker (worker.hpp) on one thread,
// fed by the trainer's announces on <prefix>POLICY and streaming chunks on <prefix>ROLLOUT.
//
//   rollout_worker --config src/rollout_worker/config/rollout_worker.yaml --producer_id=2
//   rollout_worker --weights policy.uavw --max_steps=100000 --print_stats   (fixed weights)
//   rollout_worker --weights policy.uavw --deterministic --episodes=50 --layouts=0-5
//       --episodes_csv=out.csv --print_stats   (evaluation: docs/evaluation.md; publishes nothing)
//   rollout_worker --weights policy.uavw --deterministic --episodes=200 --layouts=0-11
//       --expert=oracle --expert_share=0.5 --demo_out=demos.bin   (imitation data: docs/imitation.md)
//
// SIGINT/SIGTERM stop it cleanly: every episode in flight is ended (producer truncation) and
// sent before it exits. While its quota is used up it says so on <prefix>STATUS (liveness,
// docs/lcm_protocol.md) until the trainer announces more.
#include <atomic>
#include <chrono>
#include <climits>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "demo_file.hpp"
#include "dual_memory_policy/weight_file.hpp"
#include "episodes_csv.hpp"
#include "params.hpp"
#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/blob_assembler.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"
#include "uav_nav_lcm/envelope.hpp"
#include "uav_nav_lcm/producer_status.hpp"
#include "worker.hpp"

namespace {

std::atomic<bool> g_stop{false};

void onSignal(int) { g_stop.store(true); }

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

struct SendCounts {
  int64_t dropped = 0;  // by --drop_fraction
  int64_t statuses = 0;
  int64_t blobs = 0;  // weight files reassembled from blob pieces (weights_transport blob)
};

void printStatus(const rollout_worker::WorkerParams& p, const rollout_worker::RolloutWorker& w,
                 const uav_nav_lcm::LcmChunkPublisher* pub, const SendCounts& sc, double elapsed_s,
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
               static_cast<long long>(pub ? pub->published() : 0), static_cast<long long>(pub ? pub->failures() : 0),
               static_cast<long long>(sc.dropped), static_cast<long long>(sc.statuses),
               static_cast<long long>(w.quotaRemaining()));
}

void printStats(const rollout_worker::WorkerParams& p, const rollout_worker::RolloutWorker& w,
                const uav_nav_lcm::LcmChunkPublisher* pub, const SendCounts& sc, int64_t steps, double elapsed_s) {
  const auto& s = w.stats();
  std::string outcomes;
  for (int k = 1; k < uav_sim::kNumEpisodeOutcomes; ++k) {
    outcomes += std::string(k > 1 ? ", " : "") + "\"" + uav_sim::outcomeName(static_cast<uav_sim::EpisodeOutcome>(k)) +
                "\": " + std::to_string(s.outcomes[static_cast<size_t>(k)]);
  }
  std::printf(
      "STATS {\"producer_id\": %lld, \"envs\": %d, \"steps\": %lld, \"seconds\": %.4f, \"steps_per_s\": %.2f, "
      "\"episodes\": %lld, \"goals\": %lld, \"crashes\": %lld, \"out_of_bounds\": %lld, \"time_limits\": %lld, "
      "\"finished\": %lld, \"mean_return\": %.4f, \"collisions\": %lld, \"outcomes\": {%s}, \"chunks\": %lld, "
      "\"published\": %lld, \"publish_failures\": %lld, \"dropped\": %lld, \"statuses\": %lld, \"adoptions\": %lld, "
      "\"refusals\": %lld, \"blobs\": %lld}\n",
      static_cast<long long>(p.producer_id), p.num_envs, static_cast<long long>(steps), elapsed_s,
      elapsed_s > 0 ? static_cast<double>(steps) / elapsed_s : 0.0, static_cast<long long>(s.episodes),
      static_cast<long long>(s.goals), static_cast<long long>(s.crashes), static_cast<long long>(s.out_of_bounds),
      static_cast<long long>(s.time_limits), static_cast<long long>(s.finished),
      s.finished > 0 ? s.return_sum / static_cast<double>(s.finished) : 0.0, static_cast<long long>(s.collisions),
      outcomes.c_str(), static_cast<long long>(s.chunks), static_cast<long long>(pub ? pub->published() : 0),
      static_cast<long long>(pub ? pub->failures() : 0), static_cast<long long>(sc.dropped),
      static_cast<long long>(sc.statuses), static_cast<long long>(s.adoptions),
      static_cast<long long>(s.refusals), static_cast<long long>(sc.blobs));
  std::fflush(stdout);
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
    if (!p.deterministic) key = uav_nav_lcm::readKeyFile(p.key_file);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rollout_worker: %s\n", e.what());
    return 2;
  }
  // Mean actions are not samples of the policy: a deterministic worker opens no LCM at all,
  // so nothing of an evaluation can reach a trainer.
  const bool publishes = !p.deterministic;
  // Fixed weights are no trainer's version: their chunks go where no trainer listens.
  const bool fixed = !p.weights.empty();
  const std::string rollout_channel = fixed ? uav_nav_lcm::fixedRolloutChannel(p.channel_prefix)
                                            : uav_nav_lcm::rolloutChannel(p.channel_prefix);
  std::unique_ptr<lcm::LCM> lc;
  std::unique_ptr<uav_nav_lcm::LcmChunkPublisher> publisher;
  std::unique_ptr<uav_nav_lcm::SealedPublisher> status_out;
  std::unique_ptr<uav_nav_lcm::StatusReporter> reporter;
  SendCounts counts;
  std::mt19937_64 drop_rng(p.seed * 0x9E3779B97F4A7C15ull + static_cast<uint64_t>(p.producer_id));
  std::bernoulli_distribution drop(p.drop_fraction);
  rollout_worker::RolloutWorker::Sink sink = [](const uavnav::rollout_chunk&) {};
  if (publishes) {
    lc = std::make_unique<lcm::LCM>(p.lcm_url);
    if (!lc->good()) {
      std::fprintf(stderr, "rollout_worker: cannot open LCM %s\n", p.lcm_url.c_str());
      return 1;
    }
    publisher = std::make_unique<uav_nav_lcm::LcmChunkPublisher>(lc.get(), key, rollout_channel);
    sink = [&](const uavnav::rollout_chunk& c) {
      if (p.drop_fraction > 0.0 && drop(drop_rng)) {
        ++counts.dropped;  // its sequence number is used: the trainer sees a gap, as for a lost one
        return;
      }
      publisher->publish(c);
    };
  }
  const int64_t run_id = uav_nav_lcm::newRunId();
  if (publishes && !fixed) {
    status_out = std::make_unique<uav_nav_lcm::SealedPublisher>(lc.get(), key,
                                                                uav_nav_lcm::statusChannel(p.channel_prefix));
    reporter = std::make_unique<uav_nav_lcm::StatusReporter>(p.producer_id, run_id,
                                                             uav_nav_lcm::statusSink(status_out.get()));
  }
  // Opened once the weights are accepted, so that a refused file leaves an existing CSV alone.
  std::unique_ptr<rollout_worker::EpisodesCsvFile> csv;
  rollout_worker::RolloutWorker::EpisodeSink episode_sink = [&csv](const rollout_worker::EpisodeRow& row) {
    if (csv) csv->write(row);
  };
  std::unique_ptr<rollout_worker::DemoFile> demo;
  rollout_worker::RolloutWorker::DemoSink demo_sink = [&demo](const rollout_worker::DemoRecord& r) {
    if (demo) demo->write(r);
  };
  std::unique_ptr<rollout_worker::RolloutWorker> worker_ptr;
  try {
    worker_ptr = std::make_unique<rollout_worker::RolloutWorker>(p, sink, run_id, episode_sink, demo_sink);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rollout_worker: %s\n", e.what());
    return 2;
  }
  rollout_worker::RolloutWorker& worker = *worker_ptr;
  uav_nav_lcm::AnnounceReceiver receiver(key, uav_nav_lcm::policyChannel(p.channel_prefix), p.producer_id);
  std::unique_ptr<uav_nav_lcm::BlobAssembler> blobs;

  if (fixed) {
    uav_nav_lcm::AnnounceInfo info;
    std::string error;
    int obs_version = 0;
    if (!std::ifstream(p.weights)) {
      std::fprintf(stderr, "rollout_worker: cannot read weight file %s\n", p.weights.c_str());
      return 1;
    }
    try {
      const dual_memory_policy::WeightFile wf = dual_memory_policy::WeightFile::load(p.weights);
      info.version = static_cast<int32_t>(wf.config().policy_version);
      obs_version = wf.config().obs_version;
      info.sha256 = uav_nav_lcm::sha256File(p.weights);
    } catch (const std::exception& e) {  // the loader's message says what, not which file
      std::fprintf(stderr, "rollout_worker: %s: %s\n", p.weights.c_str(), e.what());
      return 1;
    }
    info.session_id = p.session_id;
    info.path = p.weights;
    info.quota = p.quota > 0 && p.quota < INT32_MAX ? static_cast<int32_t>(p.quota) : INT32_MAX;
    if (worker.onAnnounce(info, &error) != rollout_worker::AnnounceOutcome::kAdopted) {
      std::fprintf(stderr, "rollout_worker: %s\n", error.c_str());
      return 1;
    }
    if (publisher) publisher->setSession(p.session_id);
    if (!p.demo_out.empty()) {
      rollout_worker::DemoFileInfo di;
      di.obs_version = obs_version;
      const auto& k = p.sim.controller;
      di.action_limits = {static_cast<float>(k.action_vx_max_mps), static_cast<float>(k.action_vy_max_mps),
                          static_cast<float>(k.action_vz_max_mps), static_cast<float>(k.action_yaw_rate_max_radps)};
      di.expert = p.expert;
      di.expert_share = p.expert_share;
      di.seed = p.seed;
      try {
        demo = std::make_unique<rollout_worker::DemoFile>(p.demo_out, di);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "rollout_worker: %s\n", e.what());
        return 1;
      }
    }
  } else {
    receiver.subscribe(lc.get());
    if (p.weights_transport == "blob") {
      blobs = std::make_unique<uav_nav_lcm::BlobAssembler>(key, uav_nav_lcm::blobChannel(p.channel_prefix));
      blobs->subscribe(lc.get());
    }
  }
  try {
    if (!p.episodes_csv.empty()) csv = std::make_unique<rollout_worker::EpisodesCsvFile>(p.episodes_csv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rollout_worker: %s\n", e.what());
    return 1;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  std::string layouts;
  for (int id : p.layouts) layouts += (layouts.empty() ? "" : ",") + std::to_string(id);
  const std::string episodes = p.episodes > 0 ? std::to_string(p.episodes) + " episodes (seeds from " +
                                                    std::to_string(p.seed) + ")"
                                              : "seed " + std::to_string(p.seed);
  const std::string output = publishes ? "LCM " + p.lcm_url + ", chunks on " + rollout_channel
                                         : std::string("deterministic: nothing published");
  std::fprintf(stderr, "[rollout_worker %lld] run %lld, %d envs, layouts [%s], %s; %s, %s\n",
               static_cast<long long>(p.producer_id), static_cast<long long>(run_id), p.num_envs, layouts.c_str(),
               episodes.c_str(), output.c_str(),
               fixed ? ("fixed weights " + p.weights).c_str()
                     : ("waiting for announces on " + uav_nav_lcm::policyChannel(p.channel_prefix) +
                        (blobs ? ", weight files from blob pieces on " + uav_nav_lcm::blobChannel(p.channel_prefix)
                               : std::string(", weight files from the announced path")))
                           .c_str());

  const auto t0 = Clock::now();
  auto last_status = t0;
  int64_t accepted_seen = 0;
  int64_t pieces_seen = 0;
  int32_t no_blob_warned = -1;  // version whose announce said no pieces are sent
  uav_nav_lcm::BlobAssembler::Bytes blob_taken;  // the reassembled file last handed to the worker
  try {
    while (!g_stop.load()) {
      if (p.max_steps > 0 && worker.stats().steps >= p.max_steps) break;
      if (p.duration_s > 0 && since(t0) >= p.duration_s) break;
      if (worker.allEpisodesFlown()) break;
      if (fixed && !worker.canStep()) break;
      if (!fixed) {
        // Drain everything queued (other workers' chunks share the group) so no announce waits.
        while (lc->handleTimeout(0) > 0) {
        }
        const int64_t accepted = receiver.counters().accepted;
        const int64_t pieces = blobs ? blobs->counters().pieces : 0;
        std::optional<uav_nav_lcm::AnnounceInfo> info;
        bool take = false;
        if (accepted != accepted_seen || pieces != pieces_seen) {
          const bool announced = accepted != accepted_seen;
          accepted_seen = accepted;
          pieces_seen = pieces;
          info = receiver.latest();
          // With blob transport an announce is taken only together with its file's bytes
          // (complete, of the announced SHA-256): when they are first complete, then with every
          // repeat of the announce, as a file read from the path is.
          take = info && announced;
          if (info && blobs) {
            info->blob = blobs->bytesFor(*info);
            take = info->blob && (announced || info->blob != blob_taken);
            if (take) blob_taken = info->blob;
            counts.blobs = blobs->counters().assembled;
            if (info->blob_pieces == 0 && no_blob_warned != info->version) {
              no_blob_warned = info->version;
              std::fprintf(stderr,
                           "[rollout_worker %lld] version %d comes without blob pieces (the trainer's send_blob is "
                           "off): waiting\n",
                           static_cast<long long>(p.producer_id), info->version);
            }
          }
        }
        if (take) {
          std::string error;
          switch (worker.onAnnounce(*info, &error)) {
            case rollout_worker::AnnounceOutcome::kAdopted:
              publisher->setSession(info->session_id);
              std::fprintf(stderr,
                           "[rollout_worker %lld] policy version %d (quota %d, session %lld, curriculum stage %d, "
                           "goal radius %s, mover speed %s)\n",
                           static_cast<long long>(p.producer_id), info->version, info->quota,
                           static_cast<long long>(info->session_id), info->curriculum_stage,
                           info->goal_radius_m > 0.0 ? (std::to_string(info->goal_radius_m) + " m").c_str()
                                                     : "configured",
                           info->mover_speed_mps >= 0.0 ? (std::to_string(info->mover_speed_mps) + " m/s").c_str()
                                                        : "configured");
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
        if (reporter) reporter->stepping();
        worker.tick();
      } else if (!fixed) {
        // Quota used up: say so (again each period) until the trainer announces more.
        if (const auto wait = worker.waiting()) reporter->waiting(*wait);
        counts.statuses = reporter->sent();
        lc->handleTimeout(20);  // wait for the next announce
      }
      if (p.status_period_s > 0 &&
          std::chrono::duration<double>(Clock::now() - last_status).count() >= p.status_period_s) {
        last_status = Clock::now();
        printStatus(p, worker, publisher.get(), counts, since(t0), "status");
      }
    }
    const double elapsed_s = since(t0);
    const int64_t steps = worker.stats().steps;
    worker.finish();
    printStatus(p, worker, publisher.get(), counts, elapsed_s, "done");
    if (demo) {
      demo->flush();
      std::fprintf(stderr, "[rollout_worker %lld] %lld demonstration records (%lld steps flown by the expert) in %s\n",
                   static_cast<long long>(p.producer_id), static_cast<long long>(demo->records()),
                   static_cast<long long>(worker.stats().expert_steps), p.demo_out.c_str());
    }
    if (p.print_stats) printStats(p, worker, publisher.get(), counts, steps, elapsed_s);
  } catch (const std::exception& e) {  // the episodes CSV or the demonstrations could not be written
    std::fprintf(stderr, "rollout_worker: %s\n", e.what());
    return 1;
  }
  if (p.episodes > 0 && !worker.allEpisodesFlown()) {
    std::fprintf(stderr, "rollout_worker: stopped before all %lld episodes were flown\n",
                 static_cast<long long>(p.episodes));
    return 3;
  }
  return 0;
}

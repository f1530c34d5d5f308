// Test tool for the Python/C++ interop pytest (src/ppo_trainer/test/test_lcm_interop.py).
//   lcm_interop_probe chunks URL PREFIX KEYFILE SESSION PRODUCER_ID RUN_ID STEPS
//     publishes STEPS steps of one episode (ending by time limit) through ChunkWriter and
//     LcmChunkPublisher; obs[t][j] = t + j / 1000, u = (t, -t, 0.5, 0.25) / 100, value = t,
//     log_prob = -t, reward = 0.5 t, LSTM h before step t = t, c = -t (lstm_dim 128); it ends
//     with outcome 10 (timeout) at (12.5, -0.75, 2.25) on layout 9 with 6 movers.
//   lcm_interop_probe announce URL PREFIX KEYFILE PRODUCER_ID TIMEOUT_S
//     waits for one accepted policy_announce and prints it as one JSON line.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "uav_nav_lcm/announce_receiver.hpp"
#include "uav_nav_lcm/chunk_writer.hpp"

namespace {

int publishChunks(char** argv) {
  const std::string url = argv[2], prefix = argv[3];
  const uav_nav_lcm::Key key = uav_nav_lcm::readKeyFile(argv[4]);
  const int64_t session = std::stoll(argv[5]);
  const int64_t producer = std::stoll(argv[6]);
  const int64_t run = std::stoll(argv[7]);
  const int steps = std::stoi(argv[8]);
  lcm::LCM lc(url);
  if (!lc.good()) {
    std::cerr << "lcm_interop_probe: cannot open " << url << "\n";
    return 2;
  }
  uav_nav_lcm::LcmChunkPublisher pub(&lc, key, uav_nav_lcm::rolloutChannel(prefix));
  pub.setSession(session);
  constexpr int kObs = 371, kLstm = 128;  // observation v2 (dual_memory_policy::kObsDim, a package above this one)
  uav_nav_lcm::ChunkWriter writer({producer, run, kObs, kLstm, uav_nav_lcm::kMaxChunkSteps}, pub.sink());
  writer.beginEpisode(7);
  std::vector<float> obs(kObs), h(kLstm), c(kLstm);
  for (int t = 0; t < steps; ++t) {
    for (int j = 0; j < kObs; ++j) obs[static_cast<std::size_t>(j)] = static_cast<float>(t) + static_cast<float>(j) / 1000.0f;
    std::fill(h.begin(), h.end(), static_cast<float>(t));
    std::fill(c.begin(), c.end(), -static_cast<float>(t));
    uav_nav_lcm::StepRecord s;
    s.obs = obs.data();
    const float ft = static_cast<float>(t);
    s.u = {ft / 100.0f, -ft / 100.0f, 0.5f / 100.0f, 0.25f / 100.0f};
    s.log_prob = -ft;
    s.value = ft;
    s.reward = 0.5f * ft;
    s.reward_terms = {0.0f, 0.0f, 0.0f, 0.0f, 0.5f * ft};
    s.truncated = t == steps - 1;
    s.policy_version = 3;
    s.lstm_h = h.data();
    s.lstm_c = c.data();
    writer.addStep(s);
    // Pace the datagrams like a producer would; a burst can overrun a small socket buffer.
    if (t % uav_nav_lcm::kMaxChunkSteps == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // Outcome 10 = uav_sim::EpisodeOutcome::kTimeout.
  writer.endEpisode(uav_nav_lcm::EndReason::kTimeLimit, 1234.5f,
                    uav_nav_lcm::EpisodeEnd{10, {12.5f, -0.75f, 2.25f}, 9, 6});
  std::cout << "{\"published\": " << pub.published() << ", \"failures\": " << pub.failures() << "}" << std::endl;
  return pub.failures() == 0 ? 0 : 1;
}

int awaitAnnounce(char** argv) {
  const std::string url = argv[2], prefix = argv[3];
  const uav_nav_lcm::Key key = uav_nav_lcm::readKeyFile(argv[4]);
  const int64_t producer = std::stoll(argv[5]);
  const double timeout_s = std::stod(argv[6]);
  lcm::LCM lc(url);
  if (!lc.good()) return 2;
  uav_nav_lcm::AnnounceReceiver rx(key, uav_nav_lcm::policyChannel(prefix), producer);
  rx.subscribe(&lc);
  std::cout << "{\"ready\": true}" << std::endl;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < deadline) {
    lc.handleTimeout(50);
    if (auto a = rx.latest()) {
      const auto k = rx.counters();
      std::cout << "{\"session\": " << a->session_id << ", \"version\": " << a->version
                << ", \"sha256\": \"" << uav_nav_lcm::toHex(a->sha256.data(), a->sha256.size())
                << "\", \"path\": \"" << a->path << "\", \"quota\": " << a->quota
                << ", \"training_step\": " << a->training_step << ", \"bad_tag\": " << k.bad_tag
                << ", \"decode_failures\": " << k.decode_failures << "}" << std::endl;
      return 0;
    }
  }
  std::cerr << "lcm_interop_probe: no announce within " << timeout_s << " s\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "chunks" && argc == 9) return publishChunks(argv);
    if (mode == "announce" && argc == 7) return awaitAnnounce(argv);
  } catch (const std::exception& e) {
    std::cerr << "lcm_interop_probe: " << e.what() << "\n";
    return 2;
  }
  std::cerr << "usage: lcm_interop_probe chunks URL PREFIX KEYFILE SESSION PRODUCER_ID RUN_ID STEPS\n"
               "       lcm_interop_probe announce URL PREFIX KEYFILE PRODUCER_ID TIMEOUT_S\n";
  return 2;
}

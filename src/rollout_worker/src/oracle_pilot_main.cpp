// oracle_pilot: flies the privileged scripted pilot (uav_sim/oracle_pilot.hpp) on the fixed
// episodes an evaluation flies (ppo_trainer.evaluate: episode j on layouts[j % n] with
// simulator seed seed * 1e6 + j), through the rollout worker's simulator configuration, and
// prints one line per episode and a summary. It lives beside the worker for its YAML loader.
//
//   oracle_pilot --layouts 6-11 --episodes 48 --seed 2 [--config rollout_worker.yaml]
//       [--oracle.<field>=value ...] [--sim.<name>=value ...]
// --oracle.<field> sets a field of uav_sim::OracleParams (e.g. --oracle.n_vx=9), as it does for the
// worker's expert (params.hpp); --help lists them.
// --explore=F flies random actions (uniform within the limits, held kExploreBurst steps) on about
// a fraction F of the steps instead of the oracle's, seeded per episode: how well it recovers
// from states another pilot (a student) leads it into.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "params.hpp"
#include "uav_sim/oracle_pilot.hpp"
#include "uav_sim/simulator.hpp"

#ifndef ORACLE_DEFAULT_CONFIG
#define ORACLE_DEFAULT_CONFIG ""
#endif

namespace {

constexpr uint64_t kSeedStride = 1000000;  // ppo_trainer.evaluate's SEED_STRIDE
constexpr int kExploreBurst = 5;
constexpr uint64_t kExploreSalt = 0x4558504C4F524500ULL;

struct EpisodeResult {
  int layout = 0;
  uav_sim::EpisodeOutcome outcome = uav_sim::EpisodeOutcome::kNone;
  uint32_t steps = 0;
  int contacts = 0;
  double min_mover_gap_m = INFINITY;   // closest mover surface to the vehicle's sphere
  double min_static_gap_m = INFINITY;  // closest static obstacle or side wall
  // Label smoothness: the oracle's answers u = setpoint / limit (the imitation labels, also on
  // explored steps), differences between consecutive steps of the episode.
  std::array<double, 4> sum_abs_du{};
  int big_dvy = 0;  // steps with |du_vy| > kBigDu
  int du_steps = 0;
  double sum_uy = 0.0, sum_uy2 = 0.0;
  int u_steps = 0;
};

constexpr double kBigDu = 0.5;

double unit(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); }

// Takes one of this tool's own flags out of the flat map (the rest goes to the worker's table).
bool take(rollout_worker::FlatParams& flat, const std::string& name, std::string& value) {
  const auto it = flat.find(name);
  if (it == flat.end()) return false;
  value = it->second;
  flat.erase(it);
  return true;
}

double staticGap(const uav_sim::Simulator& sim, const Eigen::Vector3d& p) {
  double d = 0.5 * sim.config().world.width_m - std::abs(p.y());
  for (const uav_sim::Obstacle& o : sim.layout().obstacles) d = std::min(d, o.signedDistance_m(p.head<2>()));
  return d - sim.config().vehicle.collision_radius_m;
}

double moverGap(const uav_sim::Simulator& sim, const Eigen::Vector3d& p) {
  double d = INFINITY;
  const auto movers = sim.moverPositions_m();
  for (size_t i = 0; i < movers.size(); ++i) {
    d = std::min(d, (p.head<2>() - movers[i]).norm() - sim.layout().movers[i].radius_m -
                        sim.config().vehicle.collision_radius_m);
  }
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  rollout_worker::WorkerParams p;
  double explore = 0.0;
  try {
    rollout_worker::FlatParams flags = rollout_worker::parseFlags(argc - 1, argv + 1);
    std::string v;
    if (take(flags, "help", v)) {
      std::printf("usage: oracle_pilot [--config FILE.yaml] --layouts 6-11 --episodes 48 --seed 2\n"
                  "  [--explore F] [--oracle.<field>=value ...] [--sim.<name>=value ...] (rollout_worker's names)\n"
                  "oracle fields (uav_sim/oracle_pilot.hpp):\n");
      for (const std::string& name : rollout_worker::paramNames("oracle.")) std::printf("  --%s\n", name.c_str());
      return 0;
    }
    std::string config = ORACLE_DEFAULT_CONFIG;
    take(flags, "config", config);
    if (!config.empty()) rollout_worker::applyParams(rollout_worker::readYamlFile(config), p);
    if (take(flags, "explore", v)) explore = std::stod(v);
    if (!(explore >= 0.0 && explore <= 1.0)) throw std::invalid_argument("--explore must be in [0, 1]");
    rollout_worker::applyParams(flags, p);
    if (p.episodes <= 0) throw std::invalid_argument("--episodes must be > 0");
    std::printf("oracle_pilot: config %s, layouts %zu, episodes %lld, seeds %llu*1e6 + j, explore %.2f\n",
                config.empty() ? "(defaults)" : config.c_str(), p.layouts.size(),
                static_cast<long long>(p.episodes), static_cast<unsigned long long>(p.seed), explore);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "oracle_pilot: %s\n", e.what());
    return 2;
  }

  const uav_sim::ControllerParams& c = p.sim.controller;
  const std::array<double, 4> limits{c.action_vx_max_mps, c.action_vy_max_mps, c.action_vz_max_mps,
                                     c.action_yaw_rate_max_radps};
  using Clock = std::chrono::steady_clock;
  const auto t_fit = Clock::now();
  uav_sim::OraclePilot pilot(p.sim, limits, p.oracle);
  std::printf("response model fitted in %.2f s; %d plans per step\n",
              std::chrono::duration<double>(Clock::now() - t_fit).count(), pilot.planCount());

  uav_sim::Simulator sim(p.sim);
  std::vector<EpisodeResult> results;
  std::vector<double> act_ms;
  double begin_ms = 0.0;
  for (int64_t j = 0; j < p.episodes; ++j) {
    EpisodeResult r;
    r.layout = p.layouts[static_cast<size_t>(j) % p.layouts.size()];
    const uint64_t seed = p.seed * kSeedStride + static_cast<uint64_t>(j);
    sim.reset(r.layout, seed);
    const auto t_begin = Clock::now();
    pilot.beginEpisode(sim);
    begin_ms += std::chrono::duration<double, std::milli>(Clock::now() - t_begin).count();
    std::mt19937_64 rng(seed ^ kExploreSalt);
    std::array<double, 4> random_action{};
    int burst_left = 0;
    std::array<double, 4> last_u{};
    for (;;) {
      const auto t0 = Clock::now();
      std::array<double, 4> a = pilot.act(sim);
      act_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      std::array<double, 4> u;
      for (size_t i = 0; i < 4; ++i) u[i] = a[i] / limits[i];
      if (r.u_steps > 0) {
        for (size_t i = 0; i < 4; ++i) r.sum_abs_du[i] += std::abs(u[i] - last_u[i]);
        r.big_dvy += std::abs(u[1] - last_u[1]) > kBigDu;
        ++r.du_steps;
      }
      r.sum_uy += u[1];
      r.sum_uy2 += u[1] * u[1];
      ++r.u_steps;
      last_u = u;
      if (explore > 0.0) {
        if (burst_left == 0 && unit(rng) < explore / kExploreBurst) {
          burst_left = kExploreBurst;
          for (size_t i = 0; i < 4; ++i) random_action[i] = limits[i] * (2.0 * unit(rng) - 1.0);
        }
        if (burst_left > 0) {
          --burst_left;
          a = random_action;
        }
      }
      uav_sim::Setpoint sp;
      sp.vx_mps = a[0];
      sp.vy_mps = a[1];
      sp.vz_mps = a[2];
      sp.yaw_rate_radps = a[3];
      sim.setSetpoint(sp);
      const uav_sim::StepInfo& info = sim.step();
      const Eigen::Vector3d pos = sim.state().position_m;
      r.min_mover_gap_m = std::min(r.min_mover_gap_m, moverGap(sim, pos));
      r.min_static_gap_m = std::min(r.min_static_gap_m, staticGap(sim, pos));
      if (info.collided) ++r.contacts;
      if (info.done()) {
        r.outcome = info.outcome;
        r.steps = info.step;
        break;
      }
    }
    const double du_n = std::max(1, r.du_steps);
    std::printf("episode %3lld layout %3d seed %llu: %-14s steps %3u contacts %d  closest mover %.2f m, static %.2f m"
                "  |du| vx %.3f vy %.3f, |du_vy|>%.1f %.1f %%\n",
                static_cast<long long>(j), r.layout, static_cast<unsigned long long>(seed),
                uav_sim::outcomeName(r.outcome), r.steps, r.contacts, r.min_mover_gap_m, r.min_static_gap_m,
                r.sum_abs_du[0] / du_n, r.sum_abs_du[1] / du_n, kBigDu, 100.0 * r.big_dvy / du_n);
    std::fflush(stdout);
    results.push_back(r);
  }

  int success = 0, contacts = 0, episodes_with_contact = 0;
  int by_outcome[uav_sim::kNumEpisodeOutcomes] = {};
  double closest_mover = INFINITY;
  std::array<double, 4> sum_abs_du{};
  long big_dvy = 0, du_steps = 0, u_steps = 0;
  double sum_uy = 0.0, sum_uy2 = 0.0;
  for (const EpisodeResult& r : results) {
    for (size_t i = 0; i < 4; ++i) sum_abs_du[i] += r.sum_abs_du[i];
    big_dvy += r.big_dvy;
    du_steps += r.du_steps;
    u_steps += r.u_steps;
    sum_uy += r.sum_uy;
    sum_uy2 += r.sum_uy2;
    success += r.outcome == uav_sim::EpisodeOutcome::kReachedGoal;
    contacts += r.contacts;
    episodes_with_contact += r.contacts > 0;
    ++by_outcome[static_cast<int>(r.outcome)];
    closest_mover = std::min(closest_mover, r.min_mover_gap_m);
  }
  std::sort(act_ms.begin(), act_ms.end());
  double sum = 0.0;
  for (const double x : act_ms) sum += x;
  const size_t n = act_ms.size();
  std::printf("success %d/%zu (%.1f %%); outcomes:", success, results.size(), 100.0 * success / results.size());
  for (int o = 0; o < uav_sim::kNumEpisodeOutcomes; ++o) {
    if (by_outcome[o] > 0) std::printf(" %s %d", uav_sim::outcomeName(static_cast<uav_sim::EpisodeOutcome>(o)), by_outcome[o]);
  }
  std::printf("; contacts %d (in %d episodes); closest mover %.2f m\n", contacts, episodes_with_contact, closest_mover);
  const double dn = static_cast<double>(std::max(1L, du_steps));
  const double mean_uy = sum_uy / static_cast<double>(std::max(1L, u_steps));
  std::printf("labels (u = setpoint / limit, %ld steps): mean |du| vx %.3f vy %.3f vz %.3f yaw %.3f; "
              "|du_vy| > %.1f on %.1f %% of steps; vy mean %.3f std %.3f\n",
              u_steps, sum_abs_du[0] / dn, sum_abs_du[1] / dn, sum_abs_du[2] / dn, sum_abs_du[3] / dn, kBigDu,
              100.0 * static_cast<double>(big_dvy) / dn, mean_uy,
              std::sqrt(std::max(0.0, sum_uy2 / static_cast<double>(std::max(1L, u_steps)) - mean_uy * mean_uy)));
  std::printf("act(): %zu calls, mean %.3f ms, median %.3f ms, p99 %.3f ms, max %.3f ms\n", n, sum / n,
              act_ms[n / 2], act_ms[std::min(n - 1, n * 99 / 100)], act_ms[n - 1]);
  std::printf("beginEpisode(): mean %.2f ms\n", begin_ms / static_cast<double>(results.size()));
  return 0;
}

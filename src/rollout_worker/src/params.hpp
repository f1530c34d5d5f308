// The rollout worker's settings: a YAML file (config/rollout_worker.yaml) overridden by
// command-line flags `--name=value` / `--name value`, nested names joined by dots
// (`--sim.world.length_m=12`). Unknown names and malformed values are errors that name them.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "uav_sim/config.hpp"
#include "uav_sim/oracle_pilot.hpp"

namespace rollout_worker {

struct WorkerParams {
  int64_t producer_id = 1;    // distinct per worker feeding one trainer
  int num_envs = 16;
  std::vector<int> layouts{0, 1, 2, 3, 4, 5};  // env i cycles through these (uav_sim ids)
  uint64_t seed = 1;          // simulator seeds and the action sampler derive from it
  int steps_per_chunk = 32;   // <= 32 (one datagram)
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608";
  std::string channel_prefix = "UAVNAV_";
  std::string key_file = "config/lcm_hmac.key";
  // How announced weight files reach this worker: "file" reads the announced path (the
  // trainer's file system), "blob" reassembles the trainer's policy_blob_piece messages
  // (another host; the trainer needs send_blob). docs/lcm_protocol.md.
  std::string weights_transport = "file";
  // Fixed-weights mode (benchmarks, smoke runs): load this file at start instead of waiting
  // for an announce; chunks are signed with session_id and carry the file's policy version.
  std::string weights;
  int64_t session_id = 0;
  int64_t quota = 0;          // fixed-weights mode: steps before stopping, 0 = unlimited
  int64_t max_steps = 0;      // stop after this many steps in all (0 = no limit)
  double duration_s = 0.0;    // stop after this long (0 = no limit)
  double status_period_s = 10.0;
  bool print_stats = false;   // a `STATS {json}` line on exit
  // Evaluation (fixed-weights mode only): act with the mean action, as DESIGN 7 evaluates. A
  // deterministic worker publishes nothing: mean actions must never reach a trainer.
  bool deterministic = false;
  // Fixed-weights mode: fly exactly this many episodes, episode j on layouts[j % L] with
  // simulator seed `seed + j`, then stop (0 = endless episodes). docs/evaluation.md.
  int64_t episodes = 0;
  // One CSV row per episode the simulator ended (docs/evaluation.md); empty = none.
  std::string episodes_csv;
  // Imitation data (docs/imitation.md; needs deterministic): "oracle" labels every step with the
  // privileged pilot's action (uav_sim/oracle_pilot.hpp), "" none. Each step flies the expert's
  // action with probability expert_share, else the policy's mean (DAgger's mixture); demo_out
  // (needs an expert) receives one record per step (demo_file.hpp).
  std::string expert;
  double expert_share = 1.0;
  // Gaussian noise (standard deviation, normalised units) added to the expert's action where it
  // flies, the label staying clean (DART): states off the expert's path, with its corrections.
  double expert_noise = 0.0;
  std::string demo_out;
  // Tests only: drop this fraction of the chunks before sending (seeded from seed and
  // producer_id), to exercise the trainer's liveness under loss. 0 in any real run.
  double drop_fraction = 0.0;
  uav_sim::SimConfig sim;
  // The expert's planner settings (`oracle.<field>`; oracle_pilot flies them too).
  uav_sim::OracleParams oracle;
};

// name -> value as text; sequences become comma-separated lists.
using FlatParams = std::map<std::string, std::string>;

// Flattens a YAML file's mappings into dotted names. Throws std::runtime_error (file, line).
FlatParams readYamlFile(const std::string& path);

// Parses argv (without argv[0]) into name -> value; `--config FILE` is returned under "config".
// Throws std::invalid_argument on anything that is not a `--name[=value]` flag.
FlatParams parseFlags(int argc, const char* const* argv);

// Applies every entry to params; throws std::invalid_argument naming an unknown name or a
// value that does not parse or is out of range.
void applyParams(const FlatParams& flat, WorkerParams& params);

// Every settable name that starts with prefix (e.g. "oracle."), sorted: for --help listings.
std::vector<std::string> paramNames(const std::string& prefix);

// Layout list syntax: "0-5", "0,2,4", "0-2,6" (ranges inclusive).
std::vector<int> parseLayouts(const std::string& text);

// Config file (if "config" is given) then flags, validated. Throws as above.
WorkerParams loadParams(int argc, const char* const* argv);

std::string usage();

}  // namespace rollout_worker

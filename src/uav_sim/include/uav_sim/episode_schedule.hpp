// The endless episode sequence of one of N streams (an environment of a BatchSimulator, a vehicle
// of uav_sim_node): episode k of stream i flies layouts[(i + k) % size] with seed
// base_seed + i + k * N, so N streams together cover every seed once and spread the layouts.
#pragma once

#include <cstdint>
#include <vector>

namespace uav_sim {

// One episode: Simulator::reset(layout_id, seed).
struct EpisodeSpec {
  int layout_id = 0;
  uint64_t seed = 0;
};

class EpisodeSchedule {
 public:
  // Throws std::invalid_argument on an empty or invalid layout list or stream >= num_streams.
  EpisodeSchedule(std::vector<int> layouts, uint64_t base_seed, uint64_t stream, uint64_t num_streams);
  // The next episode of the sequence; advances it.
  EpisodeSpec next();
  uint64_t episodesStarted() const { return k_; }

 private:
  std::vector<int> layouts_;
  uint64_t base_seed_, stream_, num_streams_;
  uint64_t k_ = 0;
};

}  // namespace uav_sim

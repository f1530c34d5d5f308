#include "uav_sim/episode_schedule.hpp"

#include "uav_sim/simulator.hpp"

#include <stdexcept>
#include <string>

namespace uav_sim {

EpisodeSchedule::EpisodeSchedule(std::vector<int> layouts, uint64_t base_seed, uint64_t stream, uint64_t num_streams)
    : layouts_(std::move(layouts)), base_seed_(base_seed), stream_(stream), num_streams_(num_streams) {
  if (layouts_.empty()) throw std::invalid_argument("episode schedule needs at least one layout id");
  for (int id : layouts_) {
    if (!isValidLayout(id)) throw std::invalid_argument("episode schedule: invalid layout id " + std::to_string(id));
  }
  if (num_streams_ == 0 || stream_ >= num_streams_) {
    throw std::invalid_argument("episode schedule: stream " + std::to_string(stream_) + " of " +
                                std::to_string(num_streams_));
  }
}

EpisodeSpec EpisodeSchedule::next() {
  const uint64_t k = k_++;
  EpisodeSpec e;
  e.layout_id = layouts_[(stream_ + k) % layouts_.size()];
  e.seed = base_seed_ + stream_ + k * num_streams_;
  return e;
}

}  // namespace uav_sim

// N simulators stepped in one thread with the auto-reset rule of batch_simulator.hpp.
#include "uav_sim/batch_simulator.hpp"

#include <stdexcept>
#include <string>

namespace uav_sim {

struct BatchSimulator::Impl {
  std::vector<std::unique_ptr<Simulator>> envs;
  std::vector<EpisodeSchedule> schedules;  // endless episodes: one per env
  // Fixed list: the episodes, the next one to hand out, each env's current one (-1: idle).
  bool fixed = false;
  std::vector<EpisodeSpec> list;
  size_t next_in_list = 0;
  std::vector<int> list_index;
  std::vector<char> idle;
  std::vector<char> was_reset;

  // Resets env i to its next episode; false (and idle) if a fixed list has none left.
  bool startNext(int i) {
    if (fixed) {
      if (next_in_list >= list.size()) {
        idle[i] = 1;
        return false;
      }
      list_index[i] = static_cast<int>(next_in_list);
      const EpisodeSpec& e = list[next_in_list++];
      envs[i]->reset(e.layout_id, e.seed);
      return true;
    }
    const EpisodeSpec e = schedules[static_cast<size_t>(i)].next();
    envs[i]->reset(e.layout_id, e.seed);
    return true;
  }

  void makeEnvs(const SimConfig& config, int num_envs) {
    if (num_envs < 1) throw std::invalid_argument("BatchSimulator needs at least one environment");
    const auto n = static_cast<size_t>(num_envs);
    list_index.assign(n, -1);
    idle.assign(n, 0);
    was_reset.assign(n, 0);
    for (int i = 0; i < num_envs; ++i) {
      envs.push_back(std::make_unique<Simulator>(config));
      was_reset[i] = startNext(i) ? 1 : 0;
    }
  }
};

BatchSimulator::BatchSimulator(const SimConfig& config, int num_envs, std::vector<int> layouts, uint64_t base_seed)
    : impl_(std::make_unique<Impl>()) {
  for (int i = 0; i < num_envs; ++i) {
    impl_->schedules.emplace_back(layouts, base_seed, static_cast<uint64_t>(i), static_cast<uint64_t>(num_envs));
  }
  impl_->makeEnvs(config, num_envs);
}

BatchSimulator::BatchSimulator(const SimConfig& config, int num_envs, std::vector<EpisodeSpec> episodes)
    : impl_(std::make_unique<Impl>()) {
  if (episodes.empty()) throw std::invalid_argument("BatchSimulator needs at least one episode");
  for (const EpisodeSpec& e : episodes) {
    if (!isValidLayout(e.layout_id)) {
      throw std::invalid_argument("BatchSimulator: invalid layout id " + std::to_string(e.layout_id));
    }
  }
  impl_->fixed = true;
  impl_->list = std::move(episodes);
  impl_->makeEnvs(config, num_envs);
}

BatchSimulator::~BatchSimulator() = default;

int BatchSimulator::size() const { return static_cast<int>(impl_->envs.size()); }

void BatchSimulator::step(const Actions& setpoints) {
  if (setpoints.rows() != size()) {
    throw std::invalid_argument("BatchSimulator::step: expected " + std::to_string(size()) + " setpoint rows, got " +
                                std::to_string(setpoints.rows()));
  }
  for (int i = 0; i < size(); ++i) {
    impl_->was_reset[i] = 0;
    if (impl_->idle[i]) continue;
    Simulator& sim = *impl_->envs[i];
    if (sim.lastStep().done()) {
      impl_->was_reset[i] = impl_->startNext(i) ? 1 : 0;
      continue;
    }
    sim.setSetpoint(Setpoint{setpoints(i, 0), setpoints(i, 1), setpoints(i, 2), setpoints(i, 3)});
    sim.step();
  }
}

Simulator& BatchSimulator::env(int i) { return *impl_->envs.at(static_cast<size_t>(i)); }
const Simulator& BatchSimulator::env(int i) const { return *impl_->envs.at(static_cast<size_t>(i)); }
void BatchSimulator::setGoalRadius(double radius_m) {
  for (auto& env : impl_->envs) env->setGoalRadius(radius_m);
}
void BatchSimulator::setEpisodeWorldParams(const EpisodeWorldParams& params) {
  validateEpisodeWorldParams(params);
  for (auto& env : impl_->envs) env->setEpisodeWorldParams(params);
}

bool BatchSimulator::wasReset(int i) const { return impl_->was_reset.at(static_cast<size_t>(i)) != 0; }
bool BatchSimulator::idle(int i) const { return impl_->idle.at(static_cast<size_t>(i)) != 0; }
int BatchSimulator::episodeIndex(int i) const { return impl_->list_index.at(static_cast<size_t>(i)); }

bool BatchSimulator::allIdle() const {
  for (const char x : impl_->idle) {
    if (!x) return false;
  }
  return true;
}

}  // namespace uav_sim

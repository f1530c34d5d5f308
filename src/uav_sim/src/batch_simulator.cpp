// N simulators stepped in one thread with the auto-reset rule of batch_simulator.hpp.
#include "uav_sim/batch_simulator.hpp"

#include <stdexcept>

namespace uav_sim {

struct BatchSimulator::Impl {
  std::vector<std::unique_ptr<Simulator>> envs;
  std::vector<int> layouts;
  uint64_t base_seed = 0;
  std::vector<uint64_t> episode_index;  // per env: episodes started so far
  std::vector<char> was_reset;

  void startNext(int i) {
    const int n = static_cast<int>(envs.size());
    const uint64_t k = episode_index[i]++;
    const int layout = layouts[(static_cast<size_t>(i) + k) % layouts.size()];
    envs[i]->reset(layout, base_seed + static_cast<uint64_t>(i) + k * static_cast<uint64_t>(n));
  }
};

BatchSimulator::BatchSimulator(const SimConfig& config, int num_envs, std::vector<int> layouts, uint64_t base_seed)
    : impl_(std::make_unique<Impl>()) {
  if (num_envs < 1) throw std::invalid_argument("BatchSimulator needs at least one environment");
  if (layouts.empty()) throw std::invalid_argument("BatchSimulator needs at least one layout id");
  for (int id : layouts) {
    if (!isValidLayout(id)) throw std::invalid_argument("BatchSimulator: invalid layout id " + std::to_string(id));
  }
  impl_->layouts = std::move(layouts);
  impl_->base_seed = base_seed;
  impl_->episode_index.assign(static_cast<size_t>(num_envs), 0);
  impl_->was_reset.assign(static_cast<size_t>(num_envs), 1);
  for (int i = 0; i < num_envs; ++i) {
    impl_->envs.push_back(std::make_unique<Simulator>(config));
    impl_->startNext(i);
  }
}

BatchSimulator::~BatchSimulator() = default;

int BatchSimulator::size() const { return static_cast<int>(impl_->envs.size()); }

void BatchSimulator::step(const Actions& setpoints) {
  if (setpoints.rows() != size()) {
    throw std::invalid_argument("BatchSimulator::step: expected " + std::to_string(size()) + " setpoint rows, got " +
                                std::to_string(setpoints.rows()));
  }
  for (int i = 0; i < size(); ++i) {
    Simulator& sim = *impl_->envs[i];
    if (sim.lastStep().done()) {
      impl_->startNext(i);
      impl_->was_reset[i] = 1;
      continue;
    }
    sim.setSetpoint(Setpoint{setpoints(i, 0), setpoints(i, 1), setpoints(i, 2), setpoints(i, 3)});
    sim.step();
    impl_->was_reset[i] = 0;
  }
}

Simulator& BatchSimulator::env(int i) { return *impl_->envs.at(static_cast<size_t>(i)); }
const Simulator& BatchSimulator::env(int i) const { return *impl_->envs.at(static_cast<size_t>(i)); }
void BatchSimulator::setGoalRadius(double radius_m) {
  for (auto& env : impl_->envs) env->setGoalRadius(radius_m);
}

bool BatchSimulator::wasReset(int i) const { return impl_->was_reset.at(static_cast<size_t>(i)) != 0; }

}  // namespace uav_sim

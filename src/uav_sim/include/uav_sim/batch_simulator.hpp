// N independent simulators stepped together for headless rollouts (no ROS). Same episode
// boundary rule as the ROS lockstep path: the step that ends an episode leaves the terminal
// observation in place (so the caller can take its value for bootstrapping); on the next step()
// that environment is reset to the next layout/seed of its own sequence instead of stepped
// (its action row is ignored) and its observation is step 0 of the new episode.
#pragma once

#include "uav_sim/simulator.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace uav_sim {

class BatchSimulator {
 public:
  using Actions = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;  // N x [vx vy vz wz]

  // layouts: the layout ids an environment cycles through (round robin, offset per env);
  // env i uses seeds base_seed + i, base_seed + i + N, ...
  BatchSimulator(const SimConfig& config, int num_envs, std::vector<int> layouts, uint64_t base_seed);
  ~BatchSimulator();

  int size() const;
  // Setpoints in SI units (base_stabilized), one row per environment.
  void step(const Actions& setpoints);
  Simulator& env(int i);
  const Simulator& env(int i) const;
  // True for env i if the last step() reset it (its observation is step 0 of a new episode).
  bool wasReset(int i) const;
  // Simulator::setGoalRadius on every environment: each applies it from its next episode.
  void setGoalRadius(double radius_m);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav_sim

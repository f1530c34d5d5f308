// N independent simulators stepped together for headless rollouts (no ROS), on endless
// episodes (training) or on a fixed list of episodes (evaluation). Same episode
// boundary rule as the ROS lockstep path: the step that ends an episode leaves the terminal
// observation in place (so the caller can take its value for bootstrapping); on the next step()
// that environment is reset to the next layout/seed of its own sequence instead of stepped
// (its action row is ignored) and its observation is step 0 of the new episode.
#pragma once

#include "uav_sim/episode_schedule.hpp"
#include "uav_sim/simulator.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace uav_sim {

class BatchSimulator {
 public:
  using Actions = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;  // N x [vx vy vz wz]

  // Endless episodes (training): env i of N follows EpisodeSchedule(layouts, base_seed, i, N).
  BatchSimulator(const SimConfig& config, int num_envs, std::vector<int> layouts, uint64_t base_seed);
  // A fixed list of episodes (evaluation), each flown once: an env that needs an episode takes
  // the next one not yet started; when none is left it becomes idle. Episodes are deterministic
  // per (layout, seed), so which env flies which one does not change it.
  BatchSimulator(const SimConfig& config, int num_envs, std::vector<EpisodeSpec> episodes);
  ~BatchSimulator();

  int size() const;
  // Setpoints in SI units (base_stabilized), one row per environment. Idle envs are skipped.
  void step(const Actions& setpoints);
  Simulator& env(int i);
  const Simulator& env(int i) const;
  // True for env i if the last step() reset it (its observation is step 0 of a new episode).
  bool wasReset(int i) const;
  // Simulator::setGoalRadius on every environment: each applies it from its next episode.
  void setGoalRadius(double radius_m);
  // Simulator::setEpisodeWorldParams on every environment, each from its next episode; validated
  // once first, so a refused value changes no environment.
  void setEpisodeWorldParams(const EpisodeWorldParams& params);
  // Fixed list only: env i has no episode (its last one ended and the list is used up, or it
  // never had one); its Simulator keeps its last state. Always false for endless episodes.
  bool idle(int i) const;
  bool allIdle() const;
  // Fixed list only: the list index of env i's current (or last) episode; -1 otherwise.
  int episodeIndex(int i) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav_sim

// One simulated vehicle in one corridor world: ODE rigid body, PX4-like controller, lidar,
// reward and episode rules. ROS-free; uav_sim_node and the rollout worker wrap it.
// Not thread-safe: one thread drives one Simulator.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/episode_world.hpp"
#include "uav_sim/layout.hpp"
#include "uav_sim/ray_lidar.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace uav_sim {

// Layout ids: 0..5 the six static training layouts; 6..11 the same six with moving obstacles
// (dynamic variant); >= 100 the "unseen" family (generated from the id, never used in training;
// its odd ids also have moving obstacles). isDynamicLayout() in layout.hpp tells which move.
constexpr int kNumStaticLayouts = 6;
constexpr int kFirstDynamicLayout = 6;
constexpr int kFirstUnseenLayout = 100;
bool isValidLayout(int layout_id);

// An episode on a hand-built layout (tests, tooling): the vehicle starts hovering at start_m.
struct CustomEpisode {
  Layout layout;
  Eigen::Vector3d start_m = Eigen::Vector3d(1.5, 0.0, 1.5);
  double start_yaw_rad = 0.0;
  Eigen::Vector3d goal_m = Eigen::Vector3d(28.5, 0.0, 1.5);
};

class Simulator {
 public:
  explicit Simulator(const SimConfig& config);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Starts a new episode hovering at the layout's start (rotors and integrators at the hover
  // solution). Same layout + seed -> bit-identical episode. Throws std::invalid_argument on an
  // invalid layout id.
  // The constructor performs reset(0, 0), so a new Simulator is already in episode 1; episode
  // ids count resets from 1. Start y and goal y are jittered by the seed (layout.hpp).
  EpisodeStart reset(int layout_id, uint64_t seed);
  // Same, on a hand-built layout (EpisodeStart::layout_id = custom.layout.id).
  EpisodeStart reset(const CustomEpisode& custom, uint64_t seed);

  // Validates a setpoint (base_stabilized, SI) at the current simulator time. NaN/Inf or absurd
  // values are rejected (returns false, counted) and never reach the controller.
  bool setSetpoint(const Setpoint& setpoint);

  // Advances one control period (physics_rate_hz / control_rate_hz substeps) with the latest
  // accepted setpoint, or holds position if none arrived for setpoint_timeout_s. Takes a new
  // scan at the end. Calling step() after the episode ended is a logic error (throws).
  const StepInfo& step();

  const LidarScan& scan() const;       // the scan of the current observation
  // The scan another lidar (ray_lidar.hpp: any beam layout, e.g. a real vehicle's) takes at the
  // vehicle's current pose, with this simulator's range limits and noise (config().lidar) drawn
  // from a stream of its own (seeded per episode; scan() and the episode are the same with or
  // without it): one range per beam of lidar.layout(), REP-117 like scan().
  void castScan(RayLidar& lidar, std::vector<float>& ranges_m);
  VehicleState state() const;
  const StepInfo& lastStep() const;    // step 0 info right after reset
  const EpisodeStart& episode() const;
  double time_s() const;               // simulator time, monotonic across episodes
  bool holdingPosition() const;        // setpoint timed out
  uint64_t rejectedSetpoints() const;  // since construction
  const SimConfig& config() const;
  // The goal radius from the next reset() on (a training curriculum stage); 0 restores the
  // configured reward.goal_radius_m. Throws std::invalid_argument unless 0 or finite and > 0.
  void setGoalRadius(double radius_m);
  // Obstacle density, mover count and speed, lidar noise from the next reset() on (never
  // mid-episode); layouts are regenerated with them (same id and parameters -> same layout).
  // Throws std::invalid_argument naming the field (episode_world.hpp), and then nothing changes.
  void setEpisodeWorldParams(const EpisodeWorldParams& params);
  // Those the next reset() takes: the configured ones until setEpisodeWorldParams. The current
  // episode's are in config() (world, lidar).
  const EpisodeWorldParams& nextEpisodeWorldParams() const;

  const Layout& layout() const;                     // the current episode's layout
  std::vector<Eigen::Vector2d> moverPositions_m() const;  // moving obstacle centres now
  Eigen::Vector4d rotorSpeeds_radps() const;        // order in quadrotor.hpp
  double totalThrust_N() const;
  int substepsPerStep() const;
  // Moves the vehicle (tests and tooling) and retakes the scan; episode flags are unchanged.
  void placeVehicle(const VehicleState& state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav_sim

// One simulated vehicle in one corridor world: ODE rigid body, PX4-like controller, lidar,
// reward and episode rules. ROS-free; uav_sim_node and the rollout worker wrap it.
// Not thread-safe: one thread drives one Simulator.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/types.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace uav_sim {

// Layout ids: 0..5 the six static training layouts; 6..11 the same six with moving obstacles
// (dynamic variant); >= 100 the "unseen" family (generated from the id, never used in training).
constexpr int kNumStaticLayouts = 6;
constexpr int kFirstDynamicLayout = 6;
constexpr int kFirstUnseenLayout = 100;
bool isValidLayout(int layout_id);

class Simulator {
 public:
  explicit Simulator(const SimConfig& config);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Starts a new episode hovering at the layout's start (rotors and integrators at the hover
  // solution). Same layout + seed -> bit-identical episode. Throws std::invalid_argument on an
  // invalid layout id.
  EpisodeStart reset(int layout_id, uint64_t seed);

  // Validates a setpoint (base_stabilized, SI) at the current simulator time. NaN/Inf or absurd
  // values are rejected (returns false, counted) and never reach the controller.
  bool setSetpoint(const Setpoint& setpoint);

  // Advances one control period (physics_rate_hz / control_rate_hz substeps) with the latest
  // accepted setpoint, or holds position if none arrived for setpoint_timeout_s. Takes a new
  // scan at the end. Calling step() after the episode ended is a logic error (throws).
  const StepInfo& step();

  const LidarScan& scan() const;       // the scan of the current observation
  VehicleState state() const;
  const StepInfo& lastStep() const;    // step 0 info right after reset
  const EpisodeStart& episode() const;
  double time_s() const;               // simulator time, monotonic across episodes
  bool holdingPosition() const;        // setpoint timed out
  uint64_t rejectedSetpoints() const;  // since construction
  const SimConfig& config() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace uav_sim

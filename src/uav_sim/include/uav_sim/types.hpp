// Plain value types exchanged with the simulator core. SI units; frames per DESIGN 4.1:
// positions and orientations in <ns>/odom (identical to map in this simulator), body rates and
// velocities as named.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>

namespace uav_sim {

constexpr int kNumBeams = 360;

// Velocity setpoint in <ns>/base_stabilized (yaw-only frame), as MAVROS/PX4 take it.
struct Setpoint {
  double vx_mps = 0.0;
  double vy_mps = 0.0;
  double vz_mps = 0.0;
  double yaw_rate_radps = 0.0;
};

struct VehicleState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();                 // base_link origin in odom
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();      // base_link in odom
  Eigen::Vector3d linear_velocity_body_mps = Eigen::Vector3d::Zero();   // in base_link
  Eigen::Vector3d angular_velocity_body_radps = Eigen::Vector3d::Zero();// in base_link
};

// Body-fixed 360-beam scan in <ns>/laser (= base_link orientation). REP-117: +inf where nothing
// is hit within range_max, -inf under range_min.
struct LidarScan {
  std::array<float, kNumBeams> ranges_m{};
  double angle_min_rad = -M_PI;
  double angle_increment_rad = 2.0 * M_PI / kNumBeams;
  double range_min_m = 0.06;
  double range_max_m = 5.0;
  double stamp_s = 0.0;  // simulator time at which the scan was taken
};

// Raw (unscaled) reward terms of one control step, DESIGN 4.4.
struct RewardTerms {
  double goal = 0.0;
  double collision = 0.0;
  double stability = 0.0;
  double smoothness = 0.0;
  double progress = 0.0;
  double total() const { return goal + collision + stability + smoothness + progress; }
};

// Why an episode ended (DESIGN 4.4), in detail. The numbers are also the wire code of
// rollout_chunk.end_outcome and EpisodeStep.outcome (docs/lcm_protocol.md); ppo_trainer's
// lcm_codec.OUTCOME_NAMES mirrors outcomeName() below (test_evaluate.py checks it).
enum class EpisodeOutcome : uint8_t {
  kNone = 0,              // the episode goes on
  kReachedGoal = 1,       // within goal_radius_m (3-D)
  kCrashedFloor = 2,      // touched the floor
  kCrashedTilt = 3,       // tilt over crash_tilt_rad
  kCrashedPress = 4,      // contact for crash_contact_s in a row
  kCrashedNonFinite = 5,  // the physics state became NaN/Inf (never seen; ends it defined-ly)
  kOutBack = 6,           // x < 0: back out through the start end
  kOutFront = 7,          // x > length_m: through the far end
  kOutRoof = 8,           // z > height_m: above the open roof
  kOutSide = 9,           // |y| > width_m / 2: through a side wall (the tunnelling guard)
  kTimeout = 10,          // t_max_steps without termination (truncated)
};
constexpr int kNumEpisodeOutcomes = 11;

// "none", "success", "crashed_floor", ..., "timeout": the names of the CSV logs.
constexpr const char* outcomeName(EpisodeOutcome o) {
  constexpr const char* kNames[kNumEpisodeOutcomes] = {
      "none",        "success",  "crashed_floor", "crashed_tilt", "crashed_press", "crashed_nonfinite",
      "out_back",    "out_front", "out_roof",     "out_side",     "timeout"};
  const auto i = static_cast<int>(o);
  return i < kNumEpisodeOutcomes ? kNames[i] : "invalid";
}
constexpr bool isCrash(EpisodeOutcome o) { return o >= EpisodeOutcome::kCrashedFloor && o <= EpisodeOutcome::kCrashedNonFinite; }
constexpr bool isOutOfBounds(EpisodeOutcome o) { return o >= EpisodeOutcome::kOutBack && o <= EpisodeOutcome::kOutSide; }

// Outcome of one control step (the transition into the current observation).
struct StepInfo {
  uint32_t step = 0;  // index of the observation after this step; 0 right after reset
  RewardTerms reward;
  // Contact means touching an obstacle or a side wall; the floor is not a contact but a crash.
  bool collided = false;      // a new contact event began in this step
  bool in_contact = false;    // any contact in any substep of this step
  bool crashed = false;       // isCrash(outcome)
  bool reached_goal = false;
  bool out_of_bounds = false; // isOutOfBounds(outcome)
  bool terminated = false;    // crashed || reached_goal || out_of_bounds
  bool truncated = false;     // T_max reached without termination (outcome kTimeout)
  EpisodeOutcome outcome = EpisodeOutcome::kNone;  // set on the step that ends the episode
  bool done() const { return terminated || truncated; }
};

struct EpisodeStart {
  uint32_t episode_id = 0;
  int layout_id = 0;
  uint64_t seed = 0;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0.0;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
};

}  // namespace uav_sim

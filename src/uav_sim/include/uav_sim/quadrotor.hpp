// The rigid-body quadrotor: an ODE body with a sphere collision geom, four rotors with first-order
// motor lag and k_f w^2 thrust / k_m yaw torque in an X frame, and linear body drag.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>
#include <ode/ode.h>

namespace uav_sim {

constexpr double kGravity_mps2 = 9.81;

struct ControlInput {
  Eigen::Vector3d position_m;
  Eigen::Vector3d velocity_world_mps;
  Eigen::Matrix3d rotation;  // base_link -> odom
  Eigen::Vector3d angular_velocity_body_radps;
};

// Rotor order and geometry (FLU body frame, d = arm/sqrt(2)):
// 0 front-right (+d,-d), 1 rear-left (-d,+d): reaction torque +z;
// 2 front-left (+d,+d), 3 rear-right (-d,-d): reaction torque -z.
class RotorAllocation {
 public:
  explicit RotorAllocation(const VehicleParams& params);
  // [collective thrust N, torque x, y, z Nm] -> per-rotor thrust N (unclamped).
  Eigen::Vector4d rotorThrusts_N(const Eigen::Vector4d& wrench) const;
  // Per-rotor thrust N -> [collective thrust, torque x, y, z].
  Eigen::Vector4d wrench(const Eigen::Vector4d& rotor_thrusts_N) const;

 private:
  Eigen::Matrix4d allocation_;
  Eigen::Matrix4d inverse_;
};

class Quadrotor {
 public:
  // Creates the body in `world` hovering at position_m with the given yaw; rotors at hover speed.
  Quadrotor(dWorldID world, const VehicleParams& params, const Eigen::Vector3d& position_m,
            double yaw_rad);
  ~Quadrotor();
  Quadrotor(const Quadrotor&) = delete;
  Quadrotor& operator=(const Quadrotor&) = delete;

  // Integrates the motor lag over dt_s towards the commanded speeds (clamped to the speed
  // limits) and adds rotor wrench and drag to the body for the coming physics step.
  void applyRotorCommands(const Eigen::Vector4d& rotor_speed_cmd_radps, double dt_s);

  dBodyID body() const { return body_; }
  dGeomID geom() const { return geom_; }
  VehicleState state() const;
  ControlInput kinematics() const;  // the same state as the controller reads it (one conversion)
  Eigen::Vector3d position_m() const;
  Eigen::Vector3d velocityWorld_mps() const;
  Eigen::Matrix3d rotation() const;  // base_link -> odom
  const Eigen::Vector4d& rotorSpeeds_radps() const { return rotor_speeds_radps_; }
  double totalThrust_N() const;
  double hoverRotorSpeed_radps() const;
  // Overwrites pose and velocities (tooling and tests); rotors keep their speeds.
  void setState(const VehicleState& state);

 private:
  VehicleParams params_;
  RotorAllocation allocation_;
  dBodyID body_ = nullptr;
  dGeomID geom_ = nullptr;
  Eigen::Vector4d rotor_speeds_radps_ = Eigen::Vector4d::Zero();
};

}  // namespace uav_sim

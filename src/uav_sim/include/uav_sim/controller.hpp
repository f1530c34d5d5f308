// PX4-like multicopter cascade, run at the physics rate: velocity PID (or position P when
// holding) -> acceleration -> thrust vector with vertical priority and tilt limit -> attitude P on
// quaternions (reduced attitude first, yaw weighted) -> body-rate PID -> X-frame mixing into
// rotor speed commands. Pure Eigen, no ODE.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/quadrotor.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>

namespace uav_sim {

struct ControlTarget {
  bool hold_position = false;
  Eigen::Vector3d hold_position_m = Eigen::Vector3d::Zero();   // used when hold_position
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero(); // used otherwise
  double yaw_rate_radps = 0.0;                                  // 0 when holding
};

class Controller {
 public:
  Controller(const ControllerParams& params, const VehicleParams& vehicle);

  // Integrators to zero, yaw target to yaw_rad (the hover solution needs no integral).
  void reset(double yaw_rad);
  // Clips each component to the action limits, then to PX4's limits (xy speed norm, up/down
  // speed, yaw rate). The input must already be finite.
  Setpoint limitSetpoint(const Setpoint& setpoint) const;
  // Rotor speed commands for the next physics step of dt_s.
  Eigen::Vector4d update(const ControlTarget& target, const ControlInput& input, double dt_s);

  const Eigen::Vector3d& accelerationSetpoint_mps2() const { return accel_sp_mps2_; }
  const Eigen::Vector3d& rateSetpoint_radps() const { return rate_sp_radps_; }

 private:
  Eigen::Vector3d velocityToAcceleration(const Eigen::Vector3d& vel_sp, const ControlInput& in,
                                         double dt_s);
  Eigen::Vector3d thrustVector_N(const Eigen::Vector3d& accel_sp) const;
  Eigen::Vector3d attitudeToRates(const Eigen::Vector3d& thrust_dir, double yaw_rate_ff,
                                  const Eigen::Matrix3d& rotation) const;
  Eigen::Vector3d ratesToTorque(const Eigen::Vector3d& rate_sp, const Eigen::Vector3d& omega,
                                double dt_s);
  Eigen::Vector4d mix(double thrust_N, const Eigen::Vector3d& torque_Nm) const;

  ControllerParams params_;
  ControllerGains gains_;
  VehicleParams vehicle_;
  RotorAllocation allocation_;
  Eigen::Vector3d inertia_diag_kgm2_;
  double max_total_thrust_N_;
  double min_rotor_thrust_N_;
  double max_rotor_thrust_N_;

  double yaw_sp_rad_ = 0.0;
  Eigen::Vector3d vel_integral_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_integral_radps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_velocity_mps_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_filtered_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_omega_radps_ = Eigen::Vector3d::Zero();
  bool have_prev_ = false;
  Eigen::Vector3d accel_sp_mps2_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d rate_sp_radps_ = Eigen::Vector3d::Zero();
};

}  // namespace uav_sim

// PX4-like cascade (mc_pos_control velocity PID, ControlMath thrust/tilt, AttitudeControl,
// RateControl, a mixer with yaw given up first on saturation).
#include "uav_sim/controller.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace uav_sim {
namespace {

constexpr double kThrustMinFraction = 0.12;  // MPC_THR_MIN
constexpr double kYawTargetMaxLead_rad = 0.5;  // yaw target stays this close to the actual yaw

double wrapAngle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

double yawOf(const Eigen::Matrix3d& r) { return std::atan2(r(1, 0), r(0, 0)); }

}  // namespace

Controller::Controller(const ControllerParams& params, const VehicleParams& vehicle)
    : params_(params),
      gains_(params.gains),
      vehicle_(vehicle),
      allocation_(vehicle),
      inertia_diag_kgm2_(vehicle.ixx_kgm2, vehicle.iyy_kgm2, vehicle.izz_kgm2) {
  max_rotor_thrust_N_ = vehicle.thrust_coeff * vehicle.rotor_speed_max_radps * vehicle.rotor_speed_max_radps;
  min_rotor_thrust_N_ = vehicle.thrust_coeff * vehicle.rotor_speed_min_radps * vehicle.rotor_speed_min_radps;
  max_total_thrust_N_ = 4.0 * max_rotor_thrust_N_;
}

void Controller::reset(double yaw_rad) {
  yaw_sp_rad_ = yaw_rad;
  vel_integral_mps2_.setZero();
  rate_integral_radps2_.setZero();
  prev_velocity_mps_.setZero();
  accel_filtered_mps2_.setZero();
  prev_omega_radps_.setZero();
  have_prev_ = false;
  accel_sp_mps2_.setZero();
  rate_sp_radps_.setZero();
}

Setpoint Controller::limitSetpoint(const Setpoint& sp) const {
  Setpoint out;
  out.vx_mps = std::clamp(sp.vx_mps, -params_.action_vx_max_mps, params_.action_vx_max_mps);
  out.vy_mps = std::clamp(sp.vy_mps, -params_.action_vy_max_mps, params_.action_vy_max_mps);
  out.vz_mps = std::clamp(sp.vz_mps, -params_.action_vz_max_mps, params_.action_vz_max_mps);
  out.yaw_rate_radps = std::clamp(sp.yaw_rate_radps, -params_.action_yaw_rate_max_radps,
                                  params_.action_yaw_rate_max_radps);
  const double xy = std::hypot(out.vx_mps, out.vy_mps);
  if (xy > params_.xy_vel_max_mps) {
    out.vx_mps *= params_.xy_vel_max_mps / xy;
    out.vy_mps *= params_.xy_vel_max_mps / xy;
  }
  out.vz_mps = std::clamp(out.vz_mps, -params_.z_vel_max_down_mps, params_.z_vel_max_up_mps);
  out.yaw_rate_radps = std::clamp(out.yaw_rate_radps, -params_.yaw_rate_max_radps, params_.yaw_rate_max_radps);
  return out;
}

Eigen::Vector4d Controller::update(const ControlTarget& target, const ControlInput& in, double dt_s) {
  Eigen::Vector3d vel_sp = target.velocity_world_mps;
  double yaw_rate_ff = target.yaw_rate_radps;
  if (target.hold_position) {
    // PX4 hold: position P to a velocity setpoint within the action limits.
    const Eigen::Vector3d e = target.hold_position_m - in.position_m;
    Eigen::Vector2d v_xy = gains_.pos_xy_p * e.head<2>();
    const double v_xy_max = std::min(params_.action_vx_max_mps, params_.xy_vel_max_mps);
    if (v_xy.norm() > v_xy_max) v_xy *= v_xy_max / v_xy.norm();
    vel_sp << v_xy, std::clamp(gains_.pos_z_p * e.z(), -std::min(params_.action_vz_max_mps, params_.z_vel_max_down_mps),
                               std::min(params_.action_vz_max_mps, params_.z_vel_max_up_mps));
    yaw_rate_ff = 0.0;
  }
  const Eigen::Vector3d accel_sp = velocityToAcceleration(vel_sp, in, dt_s);
  const Eigen::Vector3d thrust_vec = thrustVector_N(accel_sp);
  accel_sp_mps2_ = thrust_vec / vehicle_.mass_kg - Eigen::Vector3d(0.0, 0.0, kGravity_mps2);

  // Yaw target integrates the commanded rate but may not run away from the actual yaw.
  const double yaw = yawOf(in.rotation);
  yaw_sp_rad_ = wrapAngle(yaw_sp_rad_ + yaw_rate_ff * dt_s);
  const double lead = wrapAngle(yaw_sp_rad_ - yaw);
  if (std::abs(lead) > kYawTargetMaxLead_rad) {
    yaw_sp_rad_ = wrapAngle(yaw + std::copysign(kYawTargetMaxLead_rad, lead));
  }
  rate_sp_radps_ = attitudeToRates(thrust_vec.normalized(), yaw_rate_ff, in.rotation);
  const Eigen::Vector3d torque = ratesToTorque(rate_sp_radps_, in.angular_velocity_body_radps, dt_s);
  return mix(thrust_vec.norm(), torque);
}

Eigen::Vector3d Controller::velocityToAcceleration(const Eigen::Vector3d& vel_sp, const ControlInput& in,
                                                   double dt_s) {
  const Eigen::Vector3d& v = in.velocity_world_mps;
  if (have_prev_) {
    const Eigen::Vector3d raw = (v - prev_velocity_mps_) / dt_s;
    accel_filtered_mps2_ += (raw - accel_filtered_mps2_) * (dt_s / (gains_.accel_filter_tau_s + dt_s));
  }
  prev_velocity_mps_ = v;
  const Eigen::Vector3d err = vel_sp - v;
  const Eigen::Vector3d kp(gains_.vel_xy_p, gains_.vel_xy_p, gains_.vel_z_p);
  const Eigen::Vector3d ki(gains_.vel_xy_i, gains_.vel_xy_i, gains_.vel_z_i);
  const Eigen::Vector3d kd(gains_.vel_xy_d, gains_.vel_xy_d, gains_.vel_z_d);
  vel_integral_mps2_ += ki.cwiseProduct(err) * dt_s;
  vel_integral_mps2_ = vel_integral_mps2_.cwiseMax(-gains_.vel_integral_limit_mps2)
                           .cwiseMin(gains_.vel_integral_limit_mps2);
  return kp.cwiseProduct(err) + vel_integral_mps2_ - kd.cwiseProduct(accel_filtered_mps2_);
}

Eigen::Vector3d Controller::thrustVector_N(const Eigen::Vector3d& accel_sp) const {
  // Vertical thrust first (within MPC_THR_MIN..max), then the horizontal part within the tilt
  // limit and the remaining thrust margin, like PX4's ControlMath.
  const double m = vehicle_.mass_kg;
  const double fz = std::clamp(m * (accel_sp.z() + kGravity_mps2), kThrustMinFraction * max_total_thrust_N_,
                               max_total_thrust_N_);
  Eigen::Vector2d fxy = m * accel_sp.head<2>();
  const double fxy_max = std::min(fz * std::tan(params_.tilt_max_rad),
                                  std::sqrt(std::max(0.0, max_total_thrust_N_ * max_total_thrust_N_ - fz * fz)));
  if (fxy.norm() > fxy_max) fxy *= fxy_max / fxy.norm();
  return Eigen::Vector3d(fxy.x(), fxy.y(), fz);
}

Eigen::Vector3d Controller::attitudeToRates(const Eigen::Vector3d& body_z_sp, double yaw_rate_ff,
                                            const Eigen::Matrix3d& rotation) const {
  // Desired attitude from thrust direction and yaw (PX4 bodyzToAttitude).
  const Eigen::Vector3d y_c(-std::sin(yaw_sp_rad_), std::cos(yaw_sp_rad_), 0.0);
  Eigen::Vector3d body_x = y_c.cross(body_z_sp).normalized();
  const Eigen::Vector3d body_y = body_z_sp.cross(body_x);
  Eigen::Matrix3d r_sp;
  r_sp << body_x, body_y, body_z_sp;
  const Eigen::Quaterniond q(rotation);
  Eigen::Quaterniond qd(r_sp);

  // PX4 AttitudeControl: reach the thrust direction first, then mix in yaw by its weight.
  const Eigen::Vector3d e_z = rotation.col(2);
  const Eigen::Vector3d e_z_d = r_sp.col(2);
  Eigen::Quaterniond qd_red = Eigen::Quaterniond::FromTwoVectors(e_z, e_z_d);
  if (std::abs(qd_red.x()) > 1.0 - 1e-5 || std::abs(qd_red.y()) > 1.0 - 1e-5) {
    qd_red = qd;  // 180 deg: the reduced target is ill-defined
  } else {
    qd_red = qd_red * q;
  }
  Eigen::Quaterniond q_mix = qd_red.inverse() * qd;
  if (q_mix.w() < 0.0) q_mix.coeffs() *= -1.0;
  const double yaw_w = std::clamp(gains_.att_yaw_p / gains_.att_roll_pitch_p, 0.0, 1.0);
  const double mw = std::clamp(q_mix.w(), -1.0, 1.0), mz = std::clamp(q_mix.z(), -1.0, 1.0);
  qd = qd_red * Eigen::Quaterniond(std::cos(yaw_w * std::acos(mw)), 0.0, 0.0, std::sin(yaw_w * std::asin(mz)));

  Eigen::Quaterniond qe = q.inverse() * qd;
  if (qe.w() < 0.0) qe.coeffs() *= -1.0;
  const Eigen::Vector3d eq = 2.0 * qe.vec();
  Eigen::Vector3d rate_sp(gains_.att_roll_pitch_p * eq.x(), gains_.att_roll_pitch_p * eq.y(),
                          gains_.att_roll_pitch_p * eq.z());
  rate_sp += rotation.transpose().col(2) * yaw_rate_ff;  // world z expressed in body
  rate_sp.x() = std::clamp(rate_sp.x(), -gains_.rate_roll_pitch_max_radps, gains_.rate_roll_pitch_max_radps);
  rate_sp.y() = std::clamp(rate_sp.y(), -gains_.rate_roll_pitch_max_radps, gains_.rate_roll_pitch_max_radps);
  rate_sp.z() = std::clamp(rate_sp.z(), -gains_.rate_yaw_max_radps, gains_.rate_yaw_max_radps);
  return rate_sp;
}

Eigen::Vector3d Controller::ratesToTorque(const Eigen::Vector3d& rate_sp, const Eigen::Vector3d& omega,
                                          double dt_s) {
  const Eigen::Vector3d err = rate_sp - omega;
  const Eigen::Vector3d kp(gains_.rate_roll_pitch_p, gains_.rate_roll_pitch_p, gains_.rate_yaw_p);
  const Eigen::Vector3d ki(gains_.rate_roll_pitch_i, gains_.rate_roll_pitch_i, gains_.rate_yaw_i);
  const Eigen::Vector3d kd(gains_.rate_roll_pitch_d, gains_.rate_roll_pitch_d, 0.0);
  const Eigen::Vector3d omega_dot = have_prev_ ? Eigen::Vector3d((omega - prev_omega_radps_) / dt_s)
                                               : Eigen::Vector3d::Zero();
  prev_omega_radps_ = omega;
  have_prev_ = true;
  rate_integral_radps2_ += ki.cwiseProduct(err) * dt_s;
  rate_integral_radps2_ = rate_integral_radps2_.cwiseMax(-gains_.rate_integral_limit_radps2)
                              .cwiseMin(gains_.rate_integral_limit_radps2);
  const Eigen::Vector3d ang_acc = kp.cwiseProduct(err) + rate_integral_radps2_ - kd.cwiseProduct(omega_dot);
  const Eigen::Vector3d j_omega = inertia_diag_kgm2_.cwiseProduct(omega);
  return inertia_diag_kgm2_.cwiseProduct(ang_acc) + omega.cross(j_omega);
}

Eigen::Vector4d Controller::mix(double thrust_N, const Eigen::Vector3d& torque_Nm) const {
  auto inRange = [&](const Eigen::Vector4d& t) {
    return t.minCoeff() >= min_rotor_thrust_N_ && t.maxCoeff() <= max_rotor_thrust_N_;
  };
  Eigen::Vector4d thrusts = allocation_.rotorThrusts_N(Eigen::Vector4d(thrust_N, torque_Nm.x(), torque_Nm.y(), torque_Nm.z()));
  if (!inRange(thrusts)) {
    // Saturated: give up yaw authority before roll/pitch, as PX4's mixer does.
    thrusts = allocation_.rotorThrusts_N(Eigen::Vector4d(thrust_N, torque_Nm.x(), torque_Nm.y(), 0.0));
  }
  Eigen::Vector4d speeds;
  for (int i = 0; i < 4; ++i) {
    const double t = std::clamp(thrusts[i], min_rotor_thrust_N_, max_rotor_thrust_N_);
    speeds[i] = std::sqrt(t / vehicle_.thrust_coeff);
  }
  return speeds;
}

}  // namespace uav_sim

// Quadrotor rigid body and rotor model.
#include "uav_sim/quadrotor.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>

namespace uav_sim {

RotorAllocation::RotorAllocation(const VehicleParams& params) {
  const double d = params.arm_length_m / std::sqrt(2.0);
  const double x[4] = {d, -d, d, -d};
  const double y[4] = {-d, d, d, -d};
  const double spin[4] = {1.0, 1.0, -1.0, -1.0};
  for (int i = 0; i < 4; ++i) {
    allocation_(0, i) = 1.0;
    allocation_(1, i) = y[i];                       // roll torque of an upward force at (x, y)
    allocation_(2, i) = -x[i];                      // pitch torque
    allocation_(3, i) = spin[i] * params.moment_coeff;  // reaction yaw torque
  }
  inverse_ = allocation_.inverse();
}

Eigen::Vector4d RotorAllocation::rotorThrusts_N(const Eigen::Vector4d& wrench) const {
  return inverse_ * wrench;
}

Eigen::Vector4d RotorAllocation::wrench(const Eigen::Vector4d& rotor_thrusts_N) const {
  return allocation_ * rotor_thrusts_N;
}

Quadrotor::Quadrotor(dWorldID world, const VehicleParams& params, const Eigen::Vector3d& position_m,
                     double yaw_rad)
    : params_(params), allocation_(params) {
  body_ = dBodyCreate(world);
  dMass mass;
  dMassSetZero(&mass);
  dMassSetParameters(&mass, params.mass_kg, 0.0, 0.0, 0.0, params.ixx_kgm2, params.iyy_kgm2,
                     params.izz_kgm2, 0.0, 0.0, 0.0);
  dBodySetMass(body_, &mass);
  dBodySetPosition(body_, position_m.x(), position_m.y(), position_m.z());
  const dQuaternion q = {std::cos(0.5 * yaw_rad), 0.0, 0.0, std::sin(0.5 * yaw_rad)};
  dBodySetQuaternion(body_, q);
  geom_ = dCreateSphere(nullptr, params.collision_radius_m);  // outside the world space: rays skip it
  dGeomSetBody(geom_, body_);
  rotor_speeds_radps_.setConstant(hoverRotorSpeed_radps());
}

Quadrotor::~Quadrotor() {
  dGeomDestroy(geom_);
  dBodyDestroy(body_);
}

double Quadrotor::hoverRotorSpeed_radps() const {
  return std::sqrt(params_.mass_kg * kGravity_mps2 / (4.0 * params_.thrust_coeff));
}

void Quadrotor::applyRotorCommands(const Eigen::Vector4d& rotor_speed_cmd_radps, double dt_s) {
  // Exact discretisation of the first-order lag over one physics step.
  const double alpha = 1.0 - std::exp(-dt_s / params_.motor_tau_s);
  for (int i = 0; i < 4; ++i) {
    const double cmd = std::clamp(rotor_speed_cmd_radps[i], params_.rotor_speed_min_radps,
                                  params_.rotor_speed_max_radps);
    rotor_speeds_radps_[i] += alpha * (cmd - rotor_speeds_radps_[i]);
  }
  const Eigen::Vector4d thrusts = params_.thrust_coeff * rotor_speeds_radps_.array().square().matrix();
  const Eigen::Vector4d w = allocation_.wrench(thrusts);
  dBodyAddRelForce(body_, 0.0, 0.0, w[0]);
  dBodyAddRelTorque(body_, w[1], w[2], w[3]);
  const dReal* v = dBodyGetLinearVel(body_);
  const double c = params_.linear_drag_coeff;
  dBodyAddForce(body_, -c * v[0], -c * v[1], -c * v[2]);
}

double Quadrotor::totalThrust_N() const {
  return params_.thrust_coeff * rotor_speeds_radps_.squaredNorm();
}

Eigen::Vector3d Quadrotor::position_m() const {
  const dReal* p = dBodyGetPosition(body_);
  return Eigen::Vector3d(p[0], p[1], p[2]);
}

Eigen::Vector3d Quadrotor::velocityWorld_mps() const {
  const dReal* v = dBodyGetLinearVel(body_);
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

Eigen::Matrix3d Quadrotor::rotation() const {
  const dReal* q = dBodyGetQuaternion(body_);
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}

VehicleState Quadrotor::state() const {
  const dReal* q = dBodyGetQuaternion(body_);
  const dReal* w = dBodyGetAngularVel(body_);
  VehicleState s;
  s.position_m = position_m();
  s.orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  s.linear_velocity_body_mps = r.transpose() * velocityWorld_mps();
  s.angular_velocity_body_radps = r.transpose() * Eigen::Vector3d(w[0], w[1], w[2]);
  return s;
}

ControlInput Quadrotor::kinematics() const {
  const dReal* p = dBodyGetPosition(body_);
  const dReal* q = dBodyGetQuaternion(body_);
  const dReal* v = dBodyGetLinearVel(body_);
  const dReal* w = dBodyGetAngularVel(body_);
  ControlInput k;
  k.position_m = Eigen::Vector3d(p[0], p[1], p[2]);
  k.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  k.velocity_world_mps = Eigen::Vector3d(v[0], v[1], v[2]);
  k.angular_velocity_body_radps = k.rotation.transpose() * Eigen::Vector3d(w[0], w[1], w[2]);
  return k;
}

void Quadrotor::setState(const VehicleState& state) {
  const Eigen::Quaterniond q = state.orientation.normalized();
  const Eigen::Matrix3d r = q.toRotationMatrix();
  dBodySetPosition(body_, state.position_m.x(), state.position_m.y(), state.position_m.z());
  const dQuaternion dq = {q.w(), q.x(), q.y(), q.z()};
  dBodySetQuaternion(body_, dq);
  const Eigen::Vector3d v = r * state.linear_velocity_body_mps;
  const Eigen::Vector3d w = r * state.angular_velocity_body_radps;
  dBodySetLinearVel(body_, v.x(), v.y(), v.z());
  dBodySetAngularVel(body_, w.x(), w.y(), w.z());
}

}  // namespace uav_sim

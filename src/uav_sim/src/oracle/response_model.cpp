#include "oracle/response_model.hpp"

#include "uav_sim/quadrotor.hpp"
#include "uav_sim/simulator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace uav_sim {
namespace oracle {
namespace {

constexpr int kWarmupSteps = 5;  // the first steps leave the hover start: not in the fit
constexpr uint64_t kExcitationSeed = 20240611;

double draw01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0); }

// One axis of the excitation: a level held for a random number of steps, extremes and zero
// drawn often (saturated reversals and stops are what the plans use most).
struct AxisExcitation {
  double limit = 1.0;
  double level = 0.0;
  int left = 0;
  void next(std::mt19937_64& rng, double position, double lo, double hi) {
    const double r = draw01(rng);
    level = r < 0.3 ? limit : r < 0.6 ? -limit : r < 0.75 ? 0.0 : limit * (2.0 * draw01(rng) - 1.0);
    left = 6 + static_cast<int>(draw01(rng) * 24.0);
    if (position > hi) level = -std::abs(level) - 0.3 * limit;  // head back into the box
    if (position < lo) level = std::abs(level) + 0.3 * limit;
    level = std::clamp(level, -limit, limit);
  }
  double command(std::mt19937_64& rng, double position, double lo, double hi) {
    if (--left <= 0 || (position > hi && level > 0.0) || (position < lo && level < 0.0)) next(rng, position, lo, hi);
    return level;
  }
};

}  // namespace

AxisStates horizontalState(const VehicleState& s) {
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  const Eigen::Vector3d v = r * s.linear_velocity_body_mps;
  const Eigen::Vector3d zb = r.col(2);
  const Eigen::Vector3d& w = s.angular_velocity_body_radps;
  // d(zb)/dt = R (w x e3) = R (w_y, -w_x, 0).
  const Eigen::Vector3d zb_dot = r * Eigen::Vector3d(w.y(), -w.x(), 0.0);
  const double zz = std::max(zb.z(), 0.2);
  AxisStates x;
  for (int i = 0; i < 2; ++i) {
    x(i, 0) = v(i);
    x(i, 1) = kGravity_mps2 * zb(i) / zz;  // horizontal thrust acceleration at vertical balance
    x(i, 2) = kGravity_mps2 * zb_dot(i) / zz;
  }
  return x;
}

ResponseModel fitResponseModel(const SimConfig& config, const std::array<double, 4>& limits, int steps) {
  SimConfig c = config;
  c.reward.t_max_steps = static_cast<uint32_t>(steps + 10);
  c.world.moving_obstacle_count = 0;
  Simulator sim(c);
  CustomEpisode ep;  // empty corridor; the goal is out of reach above the flight
  ep.start_m = Eigen::Vector3d(0.5 * c.world.length_m, 0.0, c.world.start_altitude_m);
  ep.goal_m = Eigen::Vector3d(0.5 * c.world.length_m, 0.0, c.world.height_m - 0.2);
  sim.reset(ep, 1);

  std::mt19937_64 rng(kExcitationSeed);
  std::array<AxisExcitation, 2> ex;
  ex[0].limit = limits[0];
  ex[1].limit = limits[1];
  const double x_lo = 0.3 * c.world.length_m, x_hi = 0.7 * c.world.length_m;
  const double y_hi = std::max(0.2, 0.5 * c.world.width_m - 0.9);

  std::vector<AxisStates> states;
  std::vector<Eigen::Vector2d> commands;
  states.reserve(static_cast<size_t>(steps) + 1);
  for (int k = 0; k < steps; ++k) {
    const VehicleState s = sim.state();
    states.push_back(horizontalState(s));
    const Eigen::Vector2d u(ex[0].command(rng, s.position_m.x(), x_lo, x_hi),
                            ex[1].command(rng, s.position_m.y(), -y_hi, y_hi));
    commands.push_back(u);
    const double yaw = std::atan2(2.0 * (s.orientation.w() * s.orientation.z() + s.orientation.x() * s.orientation.y()),
                                  1.0 - 2.0 * (s.orientation.y() * s.orientation.y() + s.orientation.z() * s.orientation.z()));
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    Setpoint sp;
    sp.vx_mps = cy * u.x() + sy * u.y();
    sp.vy_mps = -sy * u.x() + cy * u.y();
    sp.vz_mps = std::clamp(1.5 * (c.world.start_altitude_m - s.position_m.z()), -limits[2], limits[2]);
    sp.yaw_rate_radps = std::clamp(-2.0 * yaw, -limits[3], limits[3]);
    sim.setSetpoint(sp);
    if (sim.step().done()) break;
  }
  states.push_back(horizontalState(sim.state()));

  ResponseModel model;
  model.dt_s = 1.0 / c.control_rate_hz;
  model.kp = c.controller.gains.vel_xy_p;
  model.accel_max = kGravity_mps2 * std::tan(c.controller.tilt_max_rad);
  const int n = static_cast<int>(commands.size()) - kWarmupSteps;
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::MatrixXd phi(n, 4);
    Eigen::MatrixXd y(n, 3);
    for (int i = 0; i < n; ++i) {
      const size_t k = static_cast<size_t>(i + kWarmupSteps);
      phi.row(i) << states[k].row(axis), model.demand(commands[k](axis), states[k](axis, 0));
      y.row(i) = states[k + 1].row(axis);
    }
    // Normal equations with a tiny ridge: well conditioned here, deterministic.
    Eigen::Matrix4d g = phi.transpose() * phi;
    g.diagonal().array() += 1e-9 * g.diagonal().maxCoeff();
    const Eigen::Matrix<double, 4, 3> theta = g.ldlt().solve(phi.transpose() * y);
    model.axis[static_cast<size_t>(axis)].a = theta.topRows<3>().transpose();
    model.axis[static_cast<size_t>(axis)].b = theta.row(3).transpose();
  }
  return model;
}

}  // namespace oracle
}  // namespace uav_sim

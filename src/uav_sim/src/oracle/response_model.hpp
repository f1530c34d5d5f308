// The oracle's linear model of the vehicle's horizontal velocity response to velocity setpoints:
// per world axis, x_{k+1} = A x_k + B d_k over one control step, with x = [v, a, j] (velocity,
// the acceleration the tilt gives, its rate from the body rates) read from the ground truth
// state, so no command history is needed and any state (e.g. one another pilot flew into) can
// be predicted from. d_k = clamp(kp (u_k - v_k), +-a_max) is the velocity loop's acceleration
// demand with the tilt limit, the one nonlinearity that matters: a full 3 m/s reversal
// saturates it, and a model linear in u then over-predicts the braking. Fitted by least
// squares on a private Simulator flying a fixed excitation.
#pragma once

#include "uav_sim/config.hpp"
#include "uav_sim/types.hpp"

#include <Eigen/Core>

#include <array>

namespace uav_sim {
namespace oracle {

struct AxisModel {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
};

struct ResponseModel {
  std::array<AxisModel, 2> axis;  // world x, world y
  double dt_s = 0.05;             // one control step
  double kp = 1.8;                // the controller's vel_xy_p
  double accel_max = 9.81;        // g tan(tilt_max)
  double demand(double u, double v) const {
    const double d = kp * (u - v);
    return d > accel_max ? accel_max : d < -accel_max ? -accel_max : d;
  }
};

// Model state of each horizontal world axis: rows x and y, columns v, a, j.
using AxisStates = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
AxisStates horizontalState(const VehicleState& state);

// Flies `steps` control steps of a deterministic excitation (held random setpoint levels within
// limits, kept inside an empty corridor) on a private Simulator built from config, and fits the
// model. Same config -> same model.
ResponseModel fitResponseModel(const SimConfig& config, const std::array<double, 4>& limits, int steps);

}  // namespace oracle
}  // namespace uav_sim

// The oracle's plan search: two-part plans (a command for split_s, then another to the horizon)
// rolled out through the response model and scored against the static map and the movers'
// forecast. A command is a constant world-frame velocity or "follow the grid path at speed s".
// Plans that share a first part share its rollout.
#pragma once

#include "oracle/path_field.hpp"
#include "oracle/response_model.hpp"
#include "uav_sim/oracle_pilot.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace uav_sim {
namespace oracle {

struct Command {
  bool follow_path = false;
  double vx = 0.0, vy = 0.0;  // constant velocity (world frame)
  double speed = 0.0;         // path following
};

// One act()'s world: where the movers will be and what the vehicle must reach.
struct Scene {
  const PathField* field = nullptr;
  struct Lane {
    double x_m = 0.0;
    double reach_m = 0.0;  // vehicle radius + mover radius: centres closer than this touch
    const double* ys = nullptr;  // y at step k = 0..steps of the forecast
  };
  std::vector<Lane> lanes;
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();
  double goal_radius_m = 0.2;
};

// The first command chosen at the previous step, for the consistency terms.
struct Previous {
  bool valid = false;
  Eigen::Vector2d v = Eigen::Vector2d::Zero();  // the velocity setpoint answered (world frame)
  int index = -1;                               // its first command
};

class PlanScorer {
 public:
  PlanScorer(const OracleParams& params, const ResponseModel& model, const std::array<double, 4>& limits,
             double vehicle_radius_m);

  // Steps of the forecast the scene's lanes must hold (horizon plus the lane look-ahead).
  int forecastSteps() const { return horizon_steps_ + lookahead_steps_; }
  int planCount() const;
  // The best plan's first command evaluated at the vehicle's position: the world-frame
  // horizontal velocity setpoint for this step. With prev valid, the consistency terms apply;
  // *chosen (if given) receives the first command's index.
  Eigen::Vector2d best(const Scene& scene, const Eigen::Vector2d& position_m, const AxisStates& state,
                       const Previous& prev = {}, int* chosen = nullptr) const;

 private:
  struct Roll {
    double px, py;
    Eigen::Vector3d sx, sy;
  };
  Eigen::Vector2d velocityOf(const Command& c, const Scene& scene, double px, double py) const;
  void advance(Roll& r, const Eigen::Vector2d& u) const;
  // Cost of being at r after step k; true (and *final set) when the plan ends there.
  bool stepCost(const Scene& scene, const Roll& r, int k, double& acc, double* final_cost) const;
  double terminalCost(const Scene& scene, const Roll& r) const;

  OracleParams params_;
  ResponseModel model_;
  std::array<double, 4> limits_;
  double radius_m_;
  int horizon_steps_;
  int lookahead_steps_;
  std::vector<int> splits_;
  std::vector<Command> first_, second_;
};

}  // namespace oracle
}  // namespace uav_sim

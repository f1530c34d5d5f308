#include "oracle/plan_scorer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace uav_sim {
namespace oracle {
namespace {

std::vector<Command> velocityGrid(int nx, int ny, double lim_x, double lim_y) {
  std::vector<Command> out;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      Command c;
      c.vx = nx > 1 ? lim_x * (-1.0 + 2.0 * i / (nx - 1)) : 0.0;
      c.vy = ny > 1 ? lim_y * (-1.0 + 2.0 * j / (ny - 1)) : 0.0;
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace

PlanScorer::PlanScorer(const OracleParams& params, const ResponseModel& model, const std::array<double, 4>& limits,
                       double vehicle_radius_m)
    : params_(params), model_(model), limits_(limits), radius_m_(vehicle_radius_m) {
  horizon_steps_ = std::max(1, static_cast<int>(std::lround(params.horizon_s / model.dt_s)));
  lookahead_steps_ = std::max(0, static_cast<int>(std::lround(params.lane_lookahead_s / model.dt_s)));
  for (const double s : params.split_s) {
    const int k = static_cast<int>(std::lround(s / model.dt_s));
    if (k >= 1 && k < horizon_steps_) splits_.push_back(k);
  }
  std::sort(splits_.begin(), splits_.end());
  splits_.erase(std::unique(splits_.begin(), splits_.end()), splits_.end());
  if (splits_.empty()) splits_.push_back(horizon_steps_);  // one-part plans

  std::vector<Command> path;
  for (const double f : params.path_speed_fraction) {
    if (f <= 0.0) continue;
    Command c;
    c.follow_path = true;
    c.speed = f * limits[0];
    path.push_back(c);
  }
  first_ = velocityGrid(params.n_vx, params.n_vy, limits[0], limits[1]);
  first_.insert(first_.end(), path.begin(), path.end());
  second_ = velocityGrid(params.n2_vx, params.n2_vy, limits[0], limits[1]);
  second_.insert(second_.end(), path.begin(), path.end());
}

int PlanScorer::planCount() const {
  const bool two_part = splits_.back() < horizon_steps_;
  return static_cast<int>(first_.size() * splits_.size() * (two_part ? second_.size() : 1));
}

Eigen::Vector2d PlanScorer::velocityOf(const Command& c, const Scene& scene, double px, double py) const {
  if (!c.follow_path) return Eigen::Vector2d(c.vx, c.vy);
  Eigen::Vector2d v = c.speed * scene.field->direction(px, py);
  // Scale down as a whole, so that the direction along the path is kept.
  double scale = 1.0;
  if (std::abs(v.x()) > limits_[0]) scale = std::min(scale, limits_[0] / std::abs(v.x()));
  if (std::abs(v.y()) > limits_[1]) scale = std::min(scale, limits_[1] / std::abs(v.y()));
  return scale * v;
}

void PlanScorer::advance(Roll& r, const Eigen::Vector2d& u) const {
  const double vx = r.sx(0), vy = r.sy(0);
  r.sx = model_.axis[0].a * r.sx + model_.axis[0].b * model_.demand(u.x(), vx);
  r.sy = model_.axis[1].a * r.sy + model_.axis[1].b * model_.demand(u.y(), vy);
  r.px += 0.5 * model_.dt_s * (vx + r.sx(0));
  r.py += 0.5 * model_.dt_s * (vy + r.sy(0));
}

bool PlanScorer::stepCost(const Scene& scene, const Roll& r, int k, double& acc, double* final_cost) const {
  const double dt = model_.dt_s;
  const double dg = std::hypot(r.px - scene.goal_m.x(), r.py - scene.goal_m.y());
  if (dg < scene.goal_radius_m) {
    *final_cost = acc - params_.goal_bonus + params_.time_cost * k * dt;
    return true;
  }
  // Inside a hard clearance a step costs contact_cost, more the deeper and the sooner (the
  // forecast is surest early): a plan that avoids contact beats one that touches later, which
  // beats one that touches now, and one that starts in contact prefers the way out. The plan
  // goes on (it is not cut at the contact), so it cannot win by the progress it would make
  // through an obstacle.
  const double soon = 1.0 + static_cast<double>(horizon_steps_ - k) / horizon_steps_;
  const double c = scene.field->clearance(r.px, r.py) - radius_m_;
  if (c < params_.static_hard_m) {
    acc += params_.contact_cost * soon * (1.0 + (params_.static_hard_m - c) / params_.static_hard_m);
  } else if (c < params_.static_soft_m) {
    acc += params_.static_soft_cost * (params_.static_soft_m - c) * dt;
  }
  for (const Scene::Lane& lane : scene.lanes) {
    const double dx = r.px - lane.x_m;
    const double near = lane.reach_m + params_.mover_soft_m;
    if (std::abs(dx) >= near) continue;
    const double dy = r.py - lane.ys[k];
    if (std::abs(dy) >= near) continue;
    const double d = std::sqrt(dx * dx + dy * dy) - lane.reach_m;
    if (d < params_.mover_hard_m) {
      acc += params_.contact_cost * soon * (1.0 + (params_.mover_hard_m - d) / params_.mover_hard_m);
    } else if (d < params_.mover_soft_m) {
      acc += params_.mover_soft_cost * (params_.mover_soft_m - d) * dt;
    }
  }
  return false;
}

double PlanScorer::terminalCost(const Scene& scene, const Roll& r) const {
  double cost = params_.goal_distance_cost * scene.field->distanceToGoal(r.px, r.py);
  // A plan that ends inside a lane the mover sweeps soon after leaves no way out.
  for (const Scene::Lane& lane : scene.lanes) {
    const double dx = r.px - lane.x_m;
    const double reach = lane.reach_m + params_.lane_margin_m;
    if (std::abs(dx) >= reach) continue;
    const double half = std::sqrt(reach * reach - dx * dx);
    for (int j = 0; j <= lookahead_steps_; ++j) {
      if (std::abs(r.py - lane.ys[horizon_steps_ + j]) < half) {
        cost += params_.lane_cost * (1.0 - static_cast<double>(j) / (lookahead_steps_ + 1));
        break;
      }
    }
  }
  return cost;
}

Eigen::Vector2d PlanScorer::best(const Scene& scene, const Eigen::Vector2d& p0, const AxisStates& x0,
                                 const Previous& prev, int* chosen) const {
  Roll start;
  start.px = p0.x();
  start.py = p0.y();
  start.sx = x0.row(0).transpose();
  start.sy = x0.row(1).transpose();
  const int last_split = splits_.back();
  const bool two_part = last_split < horizon_steps_;

  // Branch and bound: a lower bound on a plan's final cost from its cost so far at step k. Its
  // distance to the goal can shrink by at most v_max per second (the grid path is never shorter
  // than the straight line, less a cell's rounding), and only a plan that can still reach the
  // goal can earn the bonus. Pruning by it never changes the best plan.
  const double v_max = 1.3 * std::max(std::hypot(limits_[0], limits_[1]), std::hypot(start.sx(0), start.sy(0)));
  auto lowerBound = [&](const Roll& r, double acc, int k) {
    const double d = std::hypot(r.px - scene.goal_m.x(), r.py - scene.goal_m.y());
    const double reach = v_max * (horizon_steps_ - k) * model_.dt_s;
    if (d - scene.goal_radius_m <= reach) return acc - params_.goal_bonus;
    return acc + params_.goal_distance_cost * std::max(0.0, d - reach - 2.0 * params_.grid_cell_m);
  };
  double best_cost = std::numeric_limits<double>::infinity();
  size_t best_first = 0;
  // The previous first command goes first (its cost bounds the rest early); the order does not
  // change the answer beyond ties, which go to the earlier command.
  const bool consistent = prev.valid && (params_.switch_cost > 0.0 || params_.switch_margin > 0.0);
  const size_t n_first = first_.size();
  const size_t lead = consistent && prev.index >= 0 && static_cast<size_t>(prev.index) < n_first
                          ? static_cast<size_t>(prev.index) : 0;
  for (size_t i = 0; i < n_first; ++i) {
    const size_t a = i == 0 ? lead : (i <= lead ? i - 1 : i);
    const Command& c1 = first_[a];
    Roll r = start;
    // Consistency terms: a constant per first command, so the bound below stays exact.
    double acc = 0.0;
    if (consistent) {
      const Eigen::Vector2d dv = velocityOf(c1, scene, p0.x(), p0.y()) - prev.v;
      acc = params_.switch_cost * (std::pow(dv.x() / limits_[0], 2) + std::pow(dv.y() / limits_[1], 2));
      if (static_cast<int>(a) != prev.index) acc += params_.switch_margin;
    }
    double ended_cost = 0.0;
    bool ended = false;
    size_t next_split = 0;
    for (int k = 1; k <= last_split && !ended; ++k) {
      advance(r, velocityOf(c1, scene, r.px, r.py));
      ended = stepCost(scene, r, k, acc, &ended_cost);
      if (!ended && lowerBound(r, acc, k) >= best_cost) break;  // nor can any plan with this prefix
      if (ended || k != splits_[next_split]) continue;
      ++next_split;
      if (!two_part) {
        ended_cost = acc + terminalCost(scene, r);
        ended = true;
        continue;
      }
      // Branch: every second command from this split.
      const Eigen::Vector2d v1 = velocityOf(c1, scene, r.px, r.py);
      for (const Command& c2 : second_) {
        Roll q = r;
        double acc2 = acc;
        // The switch at the split pays as the first one does, so that a plan cannot dodge the
        // consistency cost by postponing a change to its second part (step after step).
        if (consistent && params_.switch_cost > 0.0) {
          const Eigen::Vector2d dv = velocityOf(c2, scene, r.px, r.py) - v1;
          acc2 += params_.switch_cost * (std::pow(dv.x() / limits_[0], 2) + std::pow(dv.y() / limits_[1], 2));
        }
        double cost = 0.0;
        bool done = false;
        bool pruned = false;
        for (int m = k + 1; m <= horizon_steps_ && !done && !pruned; ++m) {
          advance(q, velocityOf(c2, scene, q.px, q.py));
          done = stepCost(scene, q, m, acc2, &cost);
          pruned = !done && lowerBound(q, acc2, m) >= best_cost;
        }
        if (pruned) continue;
        if (!done) cost = acc2 + terminalCost(scene, q);
        if (cost < best_cost) {
          best_cost = cost;
          best_first = a;
        }
      }
    }
    if (ended && ended_cost < best_cost) {
      best_cost = ended_cost;
      best_first = a;
    }
  }
  if (chosen != nullptr) *chosen = static_cast<int>(best_first);
  return velocityOf(first_[best_first], scene, p0.x(), p0.y());
}

}  // namespace oracle
}  // namespace uav_sim

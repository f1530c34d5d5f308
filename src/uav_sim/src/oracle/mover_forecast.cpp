#include "oracle/mover_forecast.hpp"

#include <cmath>

namespace uav_sim {
namespace oracle {

double bounceY(double y, double vy, double lo, double hi, double t, double* vy_after) {
  const double w = hi - lo;
  const double speed = std::abs(vy);
  if (w <= 0.0 || speed == 0.0) {
    if (vy_after) *vy_after = vy;
    return y;
  }
  // Unfold the bounces onto a circle of length 2w: u in [0, w) moves up, [w, 2w) moves down.
  const double period = 2.0 * w;
  double u = vy >= 0.0 ? (y - lo) : (period - (y - lo));
  u = std::fmod(u + speed * t, period);
  if (u < 0.0) u += period;
  if (u <= w) {
    if (vy_after) *vy_after = speed;
    return lo + u;
  }
  if (vy_after) *vy_after = -speed;
  return lo + (period - u);
}

void MoverForecast::begin(const std::vector<MovingObstacle>& movers, double speed_mps) {
  movers_ = movers;
  speed_mps_ = speed_mps;
  prev_y_.clear();
  have_prev_ = false;
  known_ = false;
  tracks_.clear();
}

void MoverForecast::observe(const std::vector<Eigen::Vector2d>& p, double t_s) {
  if (have_prev_ && t_s == prev_t_s_) return;
  const size_t n = std::min(p.size(), movers_.size());
  tracks_.clear();
  known_ = have_prev_;
  for (size_t i = 0; i < n; ++i) {
    const MovingObstacle& m = movers_[i];
    Track t;
    t.x_m = p[i].x();
    t.radius_m = m.radius_m;
    t.y_m = p[i].y();
    t.y_min_m = m.y_min_m;
    t.y_max_m = m.y_max_m;
    t.mover = i;
    if (have_prev_) {
      // The direction that, from the previous reading and under the bounce rule, lands
      // closest to this one; its velocity after that interval is the current one.
      const double dt = t_s - prev_t_s_;
      double v_up = 0.0, v_down = 0.0;
      const double y_up = bounceY(prev_y_[i], speed_mps_, m.y_min_m, m.y_max_m, dt, &v_up);
      const double y_down = bounceY(prev_y_[i], -speed_mps_, m.y_min_m, m.y_max_m, dt, &v_down);
      t.vy_mps = std::abs(y_up - t.y_m) <= std::abs(y_down - t.y_m) ? v_up : v_down;
      tracks_.push_back(t);
    } else {
      t.vy_mps = speed_mps_;
      tracks_.push_back(t);
      t.vy_mps = -speed_mps_;
      tracks_.push_back(t);
    }
  }
  prev_y_.resize(n);
  for (size_t i = 0; i < n; ++i) prev_y_[i] = p[i].y();
  prev_t_s_ = t_s;
  have_prev_ = true;
}

void MoverForecast::forecast(double dt_s, int steps, std::vector<double>& ys) const {
  const size_t stride = static_cast<size_t>(steps) + 1;
  ys.resize(tracks_.size() * stride);
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& t = tracks_[i];
    for (int k = 0; k <= steps; ++k) {
      ys[i * stride + static_cast<size_t>(k)] = bounceY(t.y_m, t.vy_mps, t.y_min_m, t.y_max_m, k * dt_s);
    }
  }
}

}  // namespace oracle
}  // namespace uav_sim

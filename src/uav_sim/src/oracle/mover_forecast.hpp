// The movers' exact future for the oracle: each mover moves along y at constant speed and
// bounces between its lane's y_min and y_max (World::advanceMovers), so its position and the
// direction it moves in (from two readings) give its whole future. Before the second reading
// the direction is unknown and both are forecast (two tracks per mover).
#pragma once

#include "uav_sim/layout.hpp"

#include <Eigen/Core>

#include <vector>

namespace uav_sim {
namespace oracle {

// The y of a point moving at vy_mps between lo and hi after t_s, with the bounce rule; the
// velocity it then has in *vy_after (may be null).
double bounceY(double y, double vy_mps, double lo, double hi, double t_s, double* vy_after = nullptr);

class MoverForecast {
 public:
  // New episode: the layout's lanes and the movers' speed (config().world.moving_obstacle_speed_mps).
  void begin(const std::vector<MovingObstacle>& movers, double speed_mps);
  // A reading of every mover's centre at simulator time t_s; a second reading at the same time
  // changes nothing.
  void observe(const std::vector<Eigen::Vector2d>& positions_m, double t_s);
  // Fills ys (tracks x (steps + 1), row-major) with each track's y at t + k dt, k = 0..steps.
  void forecast(double dt_s, int steps, std::vector<double>& ys) const;

  struct Track {
    double x_m = 0.0;
    double radius_m = 0.0;
    double y_m = 0.0;
    double vy_mps = 0.0;
    double y_min_m = 0.0, y_max_m = 0.0;
    size_t mover = 0;  // index in the layout's movers (two tracks share one before the direction is known)
  };
  const std::vector<Track>& tracks() const { return tracks_; }
  bool directionsKnown() const { return known_; }

 private:
  std::vector<MovingObstacle> movers_;
  double speed_mps_ = 0.0;
  std::vector<double> prev_y_;
  double prev_t_s_ = 0.0;
  bool have_prev_ = false;
  bool known_ = false;
  std::vector<Track> tracks_;
};

}  // namespace oracle
}  // namespace uav_sim

// OraclePilot: the per-episode state (static map, mover forecast) and the glue from the
// simulator's ground truth to the plan search and back to a body-frame setpoint.
#include "uav_sim/oracle_pilot.hpp"

#include "oracle/mover_forecast.hpp"
#include "oracle/path_field.hpp"
#include "oracle/plan_scorer.hpp"
#include "oracle/response_model.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace uav_sim {
namespace {

// The vehicle's yaw in odom: the base_stabilized frame's rotation about z.
double yawOf(const VehicleState& s) {
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

// A scan return this close to a mover's surface counts as seeing it (noise sd is 0.01 m; a
// vertical cylinder's surface has the same xy under any tilt of the beam).
constexpr double kSightTolerance_m = 0.05;

// Sets last_seen_s to now_s for the movers that a return of scan (taken at state s) lies on.
void markSighted(const LidarScan& scan, const VehicleState& s, const std::vector<Eigen::Vector2d>& centres,
                 const std::vector<MovingObstacle>& movers, double now_s, std::vector<double>& last_seen_s) {
  const Eigen::Matrix3d r = s.orientation.toRotationMatrix();
  const size_t n = std::min({centres.size(), movers.size(), last_seen_s.size()});
  for (size_t b = 0; b < scan.ranges_m.size(); ++b) {
    const double range = scan.ranges_m[b];
    if (!std::isfinite(range)) continue;
    const double a = scan.angle_min_rad + static_cast<double>(b) * scan.angle_increment_rad;
    const Eigen::Vector3d hit = s.position_m + range * (r * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0));
    for (size_t i = 0; i < n; ++i) {
      if ((hit.head<2>() - centres[i]).norm() <= movers[i].radius_m + kSightTolerance_m) last_seen_s[i] = now_s;
    }
  }
}

}  // namespace

struct OraclePilot::Impl {
  Impl(const SimConfig& config, const std::array<double, 4>& lim, const OracleParams& p)
      : params(p),
        limits(lim),
        model(oracle::fitResponseModel(config, lim, p.fit_steps)),
        scorer(p, model, lim, config.vehicle.collision_radius_m) {}

  OracleParams params;
  std::array<double, 4> limits;
  oracle::ResponseModel model;
  oracle::PlanScorer scorer;
  oracle::PathField field;
  oracle::MoverForecast movers;
  std::vector<double> ys;  // forecast scratch
  std::vector<double> last_seen_s;  // per mover: time of the last scan return on it (params.movers_from_scan)
  uint32_t episode_id = 0;
  bool begun = false;
  // The consistency terms' memory: the answer of the episode's last act() (prev), and for a
  // repeated call at the same simulator time the one before it (so that asking twice answers
  // the same).
  oracle::Previous prev, prev_before;
  double prev_time_s = -1.0;
};

OraclePilot::OraclePilot(const SimConfig& config, const std::array<double, 4>& limits, const OracleParams& params) {
  for (const double l : limits) {
    if (!(l > 0.0) || !std::isfinite(l)) throw std::invalid_argument("OraclePilot: limits must be finite and > 0");
  }
  if (!(params.horizon_s > 0.0)) throw std::invalid_argument("OraclePilot: horizon_s must be > 0");
  impl_ = std::make_unique<Impl>(config, limits, params);
}

OraclePilot::~OraclePilot() = default;
OraclePilot::OraclePilot(OraclePilot&&) noexcept = default;
OraclePilot& OraclePilot::operator=(OraclePilot&&) noexcept = default;

int OraclePilot::planCount() const { return impl_->scorer.planCount(); }

void OraclePilot::beginEpisode(const Simulator& sim) {
  Impl& m = *impl_;
  const SimConfig& c = sim.config();
  oracle::PathFieldParams fp;
  fp.cell_m = m.params.grid_cell_m;
  fp.vehicle_radius_m = c.vehicle.collision_radius_m;
  fp.margin_m = m.params.path_margin_m;
  m.field.build(sim.layout(), c.world, sim.episode().goal_m.head<2>(), fp);
  m.movers.begin(sim.layout().movers, c.world.moving_obstacle_speed_mps);
  m.last_seen_s.assign(sim.layout().movers.size(), -std::numeric_limits<double>::infinity());
  m.episode_id = sim.episode().episode_id;
  m.begun = true;
  m.prev = m.prev_before = oracle::Previous{};
  m.prev_time_s = -1.0;
}

std::array<double, 4> OraclePilot::act(const Simulator& sim) {
  Impl& m = *impl_;
  if (!m.begun || sim.episode().episode_id != m.episode_id) beginEpisode(sim);
  const VehicleState s = sim.state();
  const SimConfig& c = sim.config();

  const std::vector<Eigen::Vector2d> centres = sim.moverPositions_m();
  m.movers.observe(centres, sim.time_s());
  if (m.params.movers_from_scan) markSighted(sim.scan(), s, centres, sim.layout().movers, sim.time_s(), m.last_seen_s);
  m.movers.forecast(m.model.dt_s, m.scorer.forecastSteps(), m.ys);
  oracle::Scene scene;
  scene.field = &m.field;
  scene.goal_m = sim.episode().goal_m.head<2>();
  scene.goal_radius_m = std::max(0.05, c.reward.goal_radius_m - m.params.goal_radius_margin_m);
  const size_t stride = static_cast<size_t>(m.scorer.forecastSteps()) + 1;
  for (size_t i = 0; i < m.movers.tracks().size(); ++i) {
    const auto& t = m.movers.tracks()[i];
    const double last_seen_s = m.last_seen_s[t.mover];
    if (m.params.movers_from_scan && !(std::isfinite(last_seen_s) && sim.time_s() - last_seen_s <= m.params.mover_memory_s)) {
      continue;
    }
    scene.lanes.push_back({t.x_m, t.radius_m + c.vehicle.collision_radius_m, m.ys.data() + i * stride});
  }
  if (sim.time_s() != m.prev_time_s) m.prev_before = m.prev;
  oracle::Previous now;
  now.valid = true;
  now.v = m.scorer.best(scene, s.position_m.head<2>(), oracle::horizontalState(s), m.prev_before, &now.index);
  m.prev = now;
  m.prev_time_s = sim.time_s();
  const Eigen::Vector2d v_world = now.v;

  // World-frame velocity to base_stabilized (yaw-only frame); hold yaw 0 and the goal's height.
  const double yaw = yawOf(s);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  std::array<double, 4> out;
  out[0] = cy * v_world.x() + sy * v_world.y();
  out[1] = -sy * v_world.x() + cy * v_world.y();
  out[2] = m.params.z_gain * (sim.episode().goal_m.z() - s.position_m.z());
  out[3] = -m.params.yaw_gain * yaw;
  for (size_t i = 0; i < 4; ++i) out[i] = std::clamp(out[i], -m.limits[i], m.limits[i]);
  return out;
}

void OraclePilot::flew(const Simulator& sim, const std::array<double, 4>& setpoint) {
  Impl& m = *impl_;
  if (!m.params.switch_to_flown || !m.prev.valid || sim.time_s() != m.prev_time_s) return;
  const double yaw = yawOf(sim.state());
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  m.prev.v = Eigen::Vector2d(cy * setpoint[0] - sy * setpoint[1], sy * setpoint[0] + cy * setpoint[1]);
}

}  // namespace uav_sim

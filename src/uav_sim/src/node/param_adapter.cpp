#include "param_adapter.hpp"

#include "uav_sim/simulator.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

namespace uav_sim {
namespace {

// The single list of SimConfig parameters: readers and the unknown-name check both use it.
template <typename Visitor>
void forEachField(SimConfig& c, Visitor&& visit) {
  visit("physics_rate_hz", c.physics_rate_hz);
  visit("control_rate_hz", c.control_rate_hz);

  VehicleParams& v = c.vehicle;
  visit("vehicle/mass_kg", v.mass_kg);
  visit("vehicle/ixx_kgm2", v.ixx_kgm2);
  visit("vehicle/iyy_kgm2", v.iyy_kgm2);
  visit("vehicle/izz_kgm2", v.izz_kgm2);
  visit("vehicle/arm_length_m", v.arm_length_m);
  visit("vehicle/thrust_coeff", v.thrust_coeff);
  visit("vehicle/moment_coeff", v.moment_coeff);
  visit("vehicle/motor_tau_s", v.motor_tau_s);
  visit("vehicle/rotor_speed_min_radps", v.rotor_speed_min_radps);
  visit("vehicle/rotor_speed_max_radps", v.rotor_speed_max_radps);
  visit("vehicle/linear_drag_coeff", v.linear_drag_coeff);
  visit("vehicle/collision_radius_m", v.collision_radius_m);

  ControllerParams& k = c.controller;
  visit("controller/xy_vel_max_mps", k.xy_vel_max_mps);
  visit("controller/z_vel_max_up_mps", k.z_vel_max_up_mps);
  visit("controller/z_vel_max_down_mps", k.z_vel_max_down_mps);
  visit("controller/yaw_rate_max_radps", k.yaw_rate_max_radps);
  visit("controller/tilt_max_rad", k.tilt_max_rad);
  visit("controller/action_vx_max_mps", k.action_vx_max_mps);
  visit("controller/action_vy_max_mps", k.action_vy_max_mps);
  visit("controller/action_vz_max_mps", k.action_vz_max_mps);
  visit("controller/action_yaw_rate_max_radps", k.action_yaw_rate_max_radps);
  visit("controller/absurd_setpoint_limit", k.absurd_setpoint_limit);
  visit("controller/setpoint_timeout_s", k.setpoint_timeout_s);

  ControllerGains& g = c.controller.gains;
  visit("controller/gains/pos_xy_p", g.pos_xy_p);
  visit("controller/gains/pos_z_p", g.pos_z_p);
  visit("controller/gains/vel_xy_p", g.vel_xy_p);
  visit("controller/gains/vel_xy_i", g.vel_xy_i);
  visit("controller/gains/vel_xy_d", g.vel_xy_d);
  visit("controller/gains/vel_z_p", g.vel_z_p);
  visit("controller/gains/vel_z_i", g.vel_z_i);
  visit("controller/gains/vel_z_d", g.vel_z_d);
  visit("controller/gains/vel_integral_limit_mps2", g.vel_integral_limit_mps2);
  visit("controller/gains/att_roll_pitch_p", g.att_roll_pitch_p);
  visit("controller/gains/att_yaw_p", g.att_yaw_p);
  visit("controller/gains/rate_roll_pitch_max_radps", g.rate_roll_pitch_max_radps);
  visit("controller/gains/rate_yaw_max_radps", g.rate_yaw_max_radps);
  visit("controller/gains/rate_roll_pitch_p", g.rate_roll_pitch_p);
  visit("controller/gains/rate_roll_pitch_i", g.rate_roll_pitch_i);
  visit("controller/gains/rate_roll_pitch_d", g.rate_roll_pitch_d);
  visit("controller/gains/rate_yaw_p", g.rate_yaw_p);
  visit("controller/gains/rate_yaw_i", g.rate_yaw_i);
  visit("controller/gains/rate_integral_limit_radps2", g.rate_integral_limit_radps2);
  visit("controller/gains/accel_filter_tau_s", g.accel_filter_tau_s);

  LidarParams& l = c.lidar;
  visit("lidar/range_min_m", l.range_min_m);
  visit("lidar/range_max_m", l.range_max_m);
  visit("lidar/noise_sd_m", l.noise_sd_m);

  RewardParams& r = c.reward;
  visit("reward/goal_reward", r.goal_reward);
  visit("reward/goal_radius_m", r.goal_radius_m);
  visit("reward/collision_penalty", r.collision_penalty);
  visit("reward/crash_penalty", r.crash_penalty);
  visit("reward/stability_coeff", r.stability_coeff);
  visit("reward/smoothness_coeff", r.smoothness_coeff);
  visit("reward/progress_coeff", r.progress_coeff);
  visit("reward/progress_mode", r.progress_mode);
  visit("reward/gamma", r.gamma);
  visit("reward/crash_contact_s", r.crash_contact_s);
  visit("reward/crash_tilt_rad", r.crash_tilt_rad);
  visit("reward/t_max_steps", r.t_max_steps);

  WorldParams& w = c.world;
  visit("world/length_m", w.length_m);
  visit("world/width_m", w.width_m);
  visit("world/height_m", w.height_m);
  visit("world/start_x_m", w.start_x_m);
  visit("world/goal_x_m", w.goal_x_m);
  visit("world/start_altitude_m", w.start_altitude_m);
  visit("world/obstacle_density_per_m2", w.obstacle_density_per_m2);
  visit("world/moving_obstacle_count", w.moving_obstacle_count);
  visit("world/moving_obstacle_speed_mps", w.moving_obstacle_speed_mps);
}

// Parameters that are not numbers in SimConfig, read apart from forEachField.
const char* const kOtherParamNames[] = {"lidar/caster", "mode",         "layouts",        "seed",
                                        "auto_reset",   "frame_prefix", "status_period_s", "vehicles"};

[[noreturn]] void badParam(const ros::NodeHandle& pnh, const std::string& name, const char* what) {
  throw std::invalid_argument("parameter " + pnh.resolveName(name) + ": " + what);
}

class Reader {
 public:
  explicit Reader(const ros::NodeHandle& pnh) : pnh_(pnh) {}

  void operator()(const std::string& name, double& value) const {
    if (!pnh_.hasParam(name)) return;
    if (!pnh_.getParam(name, value)) badParam(pnh_, name, "expected a number");
    if (!std::isfinite(value)) badParam(pnh_, name, "must be finite");
  }
  void operator()(const std::string& name, int& value) const {
    if (!pnh_.hasParam(name)) return;
    if (!pnh_.getParam(name, value)) badParam(pnh_, name, "expected an integer");
    if (value < 0) badParam(pnh_, name, "must be >= 0");
  }
  void operator()(const std::string& name, uint32_t& value) const {
    int v = static_cast<int>(value);
    (*this)(name, v);
    if (v == 0) badParam(pnh_, name, "must be > 0");
    value = static_cast<uint32_t>(v);
  }

 private:
  const ros::NodeHandle& pnh_;
};

}  // namespace

SimConfig readSimConfig(const ros::NodeHandle& pnh) {
  SimConfig config;
  forEachField(config, Reader(pnh));
  if (pnh.hasParam("lidar/caster")) {
    std::string caster;
    if (!pnh.getParam("lidar/caster", caster)) badParam(pnh, "lidar/caster", "expected a string");
    if (caster == "analytic") {
      config.lidar.caster = LidarCaster::kAnalytic;
    } else if (caster == "ode_rays") {
      config.lidar.caster = LidarCaster::kOdeRays;
    } else {
      badParam(pnh, "lidar/caster", "expected 'analytic' or 'ode_rays'");
    }
  }
  if (config.physics_rate_hz <= 0.0) badParam(pnh, "physics_rate_hz", "must be > 0");
  if (config.control_rate_hz <= 0.0) badParam(pnh, "control_rate_hz", "must be > 0");
  const double substeps = config.physics_rate_hz / config.control_rate_hz;
  if (substeps < 1.0 || std::abs(substeps - std::round(substeps)) > 1e-9) {
    badParam(pnh, "control_rate_hz", "physics_rate_hz must be an integer multiple of it");
  }
  return config;
}

NodeParams readNodeParams(const ros::NodeHandle& pnh) {
  NodeParams p;
  std::string mode = "realtime";
  if (pnh.hasParam("mode") && !pnh.getParam("mode", mode)) badParam(pnh, "mode", "expected a string");
  if (mode == "realtime") {
    p.mode = SimMode::kRealtime;
  } else if (mode == "lockstep") {
    p.mode = SimMode::kLockstep;
  } else {
    badParam(pnh, "mode", "expected 'realtime' or 'lockstep'");
  }

  if (pnh.hasParam("layouts")) {
    int single = 0;
    if (pnh.getParam("layouts", single)) {
      p.layouts = {single};
    } else if (!pnh.getParam("layouts", p.layouts)) {
      badParam(pnh, "layouts", "expected an integer or a list of integers");
    }
  }
  if (p.layouts.empty()) badParam(pnh, "layouts", "must not be empty");
  for (int id : p.layouts) {
    if (!isValidLayout(id)) badParam(pnh, "layouts", ("invalid layout id " + std::to_string(id)).c_str());
  }

  if (pnh.hasParam("seed")) {
    int seed = 0;
    if (!pnh.getParam("seed", seed)) badParam(pnh, "seed", "expected an integer");
    if (seed < 1) badParam(pnh, "seed", "must be >= 1 (0 means 'next of the sequence' in reset_episode)");
    p.seed = static_cast<uint64_t>(seed);
  }
  if (pnh.hasParam("auto_reset") && !pnh.getParam("auto_reset", p.auto_reset)) {
    badParam(pnh, "auto_reset", "expected a bool");
  }
  if (pnh.hasParam("frame_prefix") && !pnh.getParam("frame_prefix", p.frame_prefix)) {
    badParam(pnh, "frame_prefix", "expected a string");
  }
  if (pnh.hasParam("vehicles")) {
    if (!pnh.getParam("vehicles", p.vehicles)) badParam(pnh, "vehicles", "expected a list of namespaces");
    std::set<std::string> seen;
    for (const std::string& name : p.vehicles) {
      if (name.empty() || !seen.insert(name).second) badParam(pnh, "vehicles", "names must be non-empty and unique");
    }
  }
  if (pnh.hasParam("status_period_s")) {
    if (!pnh.getParam("status_period_s", p.status_period_s)) {
      badParam(pnh, "status_period_s", "expected a number");
    }
    if (!(p.status_period_s > 0.0)) badParam(pnh, "status_period_s", "must be > 0");
  }
  return p;
}

std::vector<std::pair<std::string, double>> simConfigParams(const SimConfig& config) {
  std::vector<std::pair<std::string, double>> out;
  SimConfig copy = config;
  forEachField(copy, [&out](const std::string& name, auto& value) {
    out.emplace_back(name, static_cast<double>(value));
  });
  return out;
}

std::vector<std::string> unknownParams(const ros::NodeHandle& pnh) {
  std::set<std::string> known(std::begin(kOtherParamNames), std::end(kOtherParamNames));
  SimConfig scratch;
  forEachField(scratch, [&known](const std::string& name, auto&) { known.insert(name); });

  std::vector<std::string> all;
  std::vector<std::string> unknown;
  if (!pnh.getParamNames(all)) return unknown;
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& full : all) {
    if (full.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string name = full.substr(prefix.size());
    if (known.count(name) == 0) unknown.push_back(name);
  }
  return unknown;
}

}  // namespace uav_sim

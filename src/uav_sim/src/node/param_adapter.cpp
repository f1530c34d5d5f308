#include "param_adapter.hpp"

#include "uav_nav_ros/unknown_params.hpp"
#include "uav_sim/config_fields.hpp"
#include "uav_sim/simulator.hpp"

#include <cmath>
#include <set>
#include <stdexcept>

namespace uav_sim {
namespace {

// Parameters that are not numbers in SimConfig, read apart from forEachConfigField.
const char* const kOtherParamNames[] = {"lidar/caster", "mode",         "layouts",        "seed",
                                        "auto_reset",   "frame_prefix", "status_period_s", "vehicles",
                                        "viz/enabled",  "viz/max_rate_hz", "scan/beams", "scan/fov_deg",
                                        "publish_episode"};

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
  forEachConfigField(config, Reader(pnh));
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
  if (pnh.hasParam("viz/enabled") && !pnh.getParam("viz/enabled", p.viz)) {
    badParam(pnh, "viz/enabled", "expected a bool");
  }
  if (pnh.hasParam("viz/max_rate_hz")) {
    if (!pnh.getParam("viz/max_rate_hz", p.viz_max_rate_hz)) badParam(pnh, "viz/max_rate_hz", "expected a number");
    if (!(p.viz_max_rate_hz > 0.0) || !std::isfinite(p.viz_max_rate_hz)) {
      badParam(pnh, "viz/max_rate_hz", "must be finite and > 0");
    }
  }
  if (pnh.hasParam("scan/beams")) {
    if (!pnh.getParam("scan/beams", p.scan_beams)) badParam(pnh, "scan/beams", "expected an integer");
    if (p.scan_beams != 0 && (p.scan_beams < 2 || p.scan_beams > 4096)) {
      badParam(pnh, "scan/beams", "must be 0 (the simulator's 360 beams) or in [2, 4096]");
    }
  }
  if (pnh.hasParam("scan/fov_deg")) {
    if (!pnh.getParam("scan/fov_deg", p.scan_fov_deg)) badParam(pnh, "scan/fov_deg", "expected a number");
    if (!(p.scan_fov_deg > 0.0 && p.scan_fov_deg <= 360.0)) badParam(pnh, "scan/fov_deg", "must be in (0, 360]");
  }
  if (pnh.hasParam("publish_episode") && !pnh.getParam("publish_episode", p.publish_episode)) {
    badParam(pnh, "publish_episode", "expected a bool");
  }
  return p;
}

std::vector<std::pair<std::string, double>> simConfigParams(const SimConfig& config) {
  std::vector<std::pair<std::string, double>> out;
  SimConfig copy = config;
  forEachConfigField(copy, [&out](const std::string& name, auto& value) {
    out.emplace_back(name, static_cast<double>(value));
  });
  return out;
}

std::vector<std::string> unknownParams(const ros::NodeHandle& pnh) {
  std::set<std::string> known(std::begin(kOtherParamNames), std::end(kOtherParamNames));
  SimConfig scratch;
  forEachConfigField(scratch, [&known](const std::string& name, auto&) { known.insert(name); });
  return uav_nav_ros::unknownParams(pnh, known);
}

}  // namespace uav_sim

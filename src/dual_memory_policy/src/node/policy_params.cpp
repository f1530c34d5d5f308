#include "policy_params.hpp"

#include "node_logic.hpp"

#include "uav_nav_ros/unknown_params.hpp"

#include <cctype>
#include <cmath>
#include <iterator>
#include <set>
#include <stdexcept>

namespace dual_memory_policy {
namespace node {
namespace {

const char* const kParamNames[] = {"weights", "mode", "enabled", "action_scale", "zero_when_disabled", "goal", "sensor_timeout_s",
                                   "frame_prefix", "seed", "diagnostics_period_s",
                                   "latency_window", "overrun_threshold_s", "wait_for_episode", "stream", "lcm_url",
                                   "lcm_channel_prefix", "lcm_key_file", "producer_id"};

[[noreturn]] void badParam(const ros::NodeHandle& pnh, const std::string& name,
                           const std::string& what) {
  throw std::invalid_argument("parameter " + pnh.resolveName(name) + ": " + what);
}

template <typename T>
bool readOptional(const ros::NodeHandle& pnh, const std::string& name, T& value,
                  const char* expected) {
  if (!pnh.hasParam(name)) return false;
  if (!pnh.getParam(name, value)) badParam(pnh, name, std::string("expected ") + expected);
  return true;
}

void readPositive(const ros::NodeHandle& pnh, const std::string& name, double& value) {
  if (readOptional(pnh, name, value, "a number") && !(std::isfinite(value) && value > 0.0)) {
    badParam(pnh, name, "must be a finite number > 0");
  }
}

// [x, y, z] with ints or doubles (YAML writes 28 as an int; roscpp's vector<double> refuses it).
Eigen::Vector3d readPoint(const ros::NodeHandle& pnh, const std::string& name,
                          XmlRpc::XmlRpcValue& value) {
  const char* expected = "expected a list [x, y, z] of 3 finite numbers (map frame, m)";
  if (value.getType() != XmlRpc::XmlRpcValue::TypeArray || value.size() != 3) {
    badParam(pnh, name, expected);
  }
  Eigen::Vector3d point;
  for (int i = 0; i < 3; ++i) {
    XmlRpc::XmlRpcValue& v = value[i];
    if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) {
      point[i] = static_cast<int>(v);
    } else if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) {
      point[i] = static_cast<double>(v);
    } else {
      badParam(pnh, name, expected);
    }
    if (!std::isfinite(point[i])) badParam(pnh, name, expected);
  }
  return point;
}

}  // namespace

const char* modeName(PolicyMode mode) {
  return mode == PolicyMode::kExplore ? "explore" : "deterministic";
}

PolicyNodeParams readPolicyNodeParams(const ros::NodeHandle& pnh) {
  PolicyNodeParams p;
  readOptional(pnh, "stream", p.stream, "a bool");
  // A streaming node may take its first weights from the trainer's first announce.
  if ((!readOptional(pnh, "weights", p.weights, "a file path") || p.weights.empty()) && !p.stream) {
    badParam(pnh, "weights", "required: the policy weight file (docs/weight_format.md)");
  }
  std::string mode = modeName(p.mode);
  readOptional(pnh, "mode", mode, "a string");
  if (mode == "deterministic") {
    p.mode = PolicyMode::kDeterministic;
  } else if (mode == "explore") {
    p.mode = PolicyMode::kExplore;
  } else {
    badParam(pnh, "mode", "expected 'deterministic' or 'explore', got '" + mode + "'");
  }
  readOptional(pnh, "enabled", p.enabled, "a bool");
  readOptional(pnh, "zero_when_disabled", p.zero_when_disabled, "a bool");
  readOptional(pnh, "wait_for_episode", p.wait_for_episode, "a bool");

  XmlRpc::XmlRpcValue goal;
  if (readOptional(pnh, "goal", goal, "a list [x, y, z] of numbers")) {
    p.goal_map_m = readPoint(pnh, "goal", goal);
  }

  readPositive(pnh, "sensor_timeout_s", p.sensor_timeout_s);
  readOptional(pnh, "frame_prefix", p.frame_prefix, "a string");
  int seed = 0;
  if (readOptional(pnh, "seed", seed, "an integer")) {
    if (seed < 0) badParam(pnh, "seed", "must be >= 0 (0: drawn from the OS)");
    p.seed = static_cast<uint64_t>(seed);
  }
  readPositive(pnh, "diagnostics_period_s", p.diagnostics_period_s);
  if (readOptional(pnh, "latency_window", p.latency_window, "an integer") &&
      p.latency_window < 1) {
    badParam(pnh, "latency_window", "must be >= 1");
  }
  readPositive(pnh, "overrun_threshold_s", p.overrun_threshold_s);

  if (p.stream && p.mode != PolicyMode::kExplore) {
    badParam(pnh, "stream", "needs mode 'explore': chunks of mean actions must never reach a trainer");
  }
  readOptional(pnh, "action_scale", p.action_scale, "a number");
  const std::string scale_error = actionScaleError(p.action_scale, p.stream);
  if (!scale_error.empty()) badParam(pnh, "action_scale", scale_error);
  readOptional(pnh, "lcm_url", p.lcm_url, "a string");
  readOptional(pnh, "lcm_channel_prefix", p.lcm_channel_prefix, "a string");
  for (char ch : p.lcm_channel_prefix) {
    // LCM subscribes by regular expression.
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_') {
      badParam(pnh, "lcm_channel_prefix", "only letters, digits and '_' (LCM channels are regexes)");
    }
  }
  readOptional(pnh, "lcm_key_file", p.lcm_key_file, "a file path");
  int producer_id = 0;
  if (readOptional(pnh, "producer_id", producer_id, "an integer")) {
    if (producer_id < 0) badParam(pnh, "producer_id", "must be >= 0");
    p.producer_id = producer_id;
  }
  return p;
}

std::vector<std::string> unknownPolicyNodeParams(const ros::NodeHandle& pnh) {
  return uav_nav_ros::unknownParams(pnh, {std::begin(kParamNames), std::end(kParamNames)});
}

std::string framePrefix(const ros::NodeHandle& nh, const ros::NodeHandle& pnh,
                        const PolicyNodeParams& params) {
  if (pnh.hasParam("frame_prefix")) return params.frame_prefix;
  std::string prefix = nh.getNamespace();
  while (!prefix.empty() && prefix.front() == '/') prefix.erase(0, 1);
  return prefix;
}

}  // namespace node
}  // namespace dual_memory_policy

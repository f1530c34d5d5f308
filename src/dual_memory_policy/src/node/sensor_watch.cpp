#include "sensor_watch.hpp"

#include <cstdio>

namespace dual_memory_policy {
namespace node {
namespace {

// "" if `what` was received within the timeout, else why not.
std::string silenceOf(const char* what, int64_t last_ns, int64_t now_ns, double timeout_s) {
  char buf[96];
  if (last_ns == 0) {
    std::snprintf(buf, sizeof(buf), "no valid %s received yet", what);
    return buf;
  }
  const double age_s = static_cast<double>(now_ns - last_ns) * 1e-9;
  if (age_s <= timeout_s) return "";
  std::snprintf(buf, sizeof(buf), "no valid %s for %.2f s", what, age_s);
  return buf;
}

}  // namespace

std::string SensorWatch::silence(int64_t now_ns) const {
  std::string why = silenceOf("scan", last_scan_ns_, now_ns, timeout_s_);
  return why.empty() ? silenceOf("odometry", last_odom_ns_, now_ns, timeout_s_) : why;
}

std::string SensorWatch::watchdog(int64_t now_ns) {
  if (first_tick_ns_ == 0) first_tick_ns_ = now_ns;
  const bool never_received = last_scan_ns_ == 0 || last_odom_ns_ == 0;
  if (never_received && (first_tick_ns_ == 0 || (now_ns - first_tick_ns_) * 1e-9 <= timeout_s_)) return "";
  std::string why = silence(now_ns);
  if (!why.empty() && !silent_) {
    silent_ = true;
    ++timeouts_;
  }
  return why;
}

SensorWatch::Answering SensorWatch::answering(int64_t now_ns) {
  if (!silence(now_ns).empty()) return Answering::kSilent;
  if (!silent_) return Answering::kLive;
  silent_ = false;
  return Answering::kResumed;
}

}  // namespace node
}  // namespace dual_memory_policy

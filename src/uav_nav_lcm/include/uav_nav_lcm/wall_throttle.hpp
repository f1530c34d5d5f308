// Lets a log message through at most once per period of steady (wall) time and counts the ones
// it held back. rosconsole's *_THROTTLE follows ros::Time, which in lockstep runs many times
// faster than the wall clock. Header-only: the simulator and policy nodes both use it.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>

namespace uav_nav_lcm {

class WallThrottle {
 public:
  explicit WallThrottle(double period_s) : period_(std::chrono::duration<double>(period_s)) {}
  // True if a message may be logged now; suppressed() then says how many were held back since.
  bool ready() { return ready(std::chrono::steady_clock::now()); }
  bool ready(std::chrono::steady_clock::time_point now) {
    if (last_ && now - *last_ < period_) {
      ++suppressed_;
      return false;
    }
    last_ = now;
    reported_suppressed_ = suppressed_;
    suppressed_ = 0;
    return true;
  }
  uint64_t suppressed() const { return reported_suppressed_; }

 private:
  std::chrono::duration<double> period_;
  std::optional<std::chrono::steady_clock::time_point> last_;
  uint64_t suppressed_ = 0, reported_suppressed_ = 0;
};

}  // namespace uav_nav_lcm

// When the policy node's sensors count as silent (docs/policy_node.md, Safety): no valid scan or
// no valid odometry for more than ~sensor_timeout_s of ROS time. Times are ROS times in ns, 0
// meaning "never". No ROS headers; test/test_sensor_watch.cpp checks it without a master.
#pragma once

#include <cstdint>
#include <string>

namespace dual_memory_policy {
namespace node {

class SensorWatch {
 public:
  explicit SensorWatch(double timeout_s) : timeout_s_(timeout_s) {}

  void scanReceived(int64_t t_ns) { last_scan_ns_ = t_ns; }
  void odometryReceived(int64_t t_ns) { last_odom_ns_ = t_ns; }

  // Why the sensors are silent at now_ns ("no valid scan for 0.31 s", ...), or "" if not.
  std::string silence(int64_t now_ns) const;
  // The watchdog's tick: why a zero setpoint is due, or "". The first tick of a silence counts
  // a timeout. A sensor never received is silent here only once the timeout has passed since
  // the first tick with a clock (now_ns > 0): a lockstep simulator's clock waits for the node's
  // first answer, and a zero stamped with it would be taken as that answer.
  std::string watchdog(int64_t now_ns);

  enum class Answering {
    kSilent,   // no answer: the watchdog sends zeros
    kResumed,  // the first answer after a silence: the memory starts afresh (its steps are 50 ms
               // apart, a silence breaks that)
    kLive,
  };
  // A scan is about to be answered.
  Answering answering(int64_t now_ns);

  // Between the watchdog's first silent tick and the next answer with live sensors.
  bool silent() const { return silent_; }
  uint64_t timeouts() const { return timeouts_; }

 private:
  double timeout_s_;
  int64_t last_scan_ns_ = 0, last_odom_ns_ = 0;
  int64_t first_tick_ns_ = 0;
  bool silent_ = false;
  uint64_t timeouts_ = 0;
};

}  // namespace node
}  // namespace dual_memory_policy

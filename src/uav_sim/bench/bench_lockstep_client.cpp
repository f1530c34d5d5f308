// Lockstep echo client: answers every scan at once with a zero TwistStamped carrying the scan's
// stamp (the fastest possible policy), so the loop measures the ROS path alone: sim step,
// serialisation, two TCP hops. Prints human-readable figures and BENCH lines, then shuts down.
// Params: ~steps (measured steps, default 5000), ~warmup_steps (default 200), ~bench_name
// (prefix of the BENCH names, default sim.lockstep), ~vehicles (vehicles sharing the clock, 1).
#include <geometry_msgs/TwistStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

class EchoClient {
 public:
  EchoClient(ros::NodeHandle& nh, int warmup_steps, int steps, std::string bench_name, int vehicles)
      : warmup_steps_(warmup_steps), steps_(steps), bench_name_(std::move(bench_name)), vehicles_(vehicles) {
    roundtrip_us_.reserve(static_cast<size_t>(steps));
    pub_ = nh.advertise<geometry_msgs::TwistStamped>("mavros/setpoint_velocity/cmd_vel", 10);
    sub_ = nh.subscribe("scan", 10, &EchoClient::onScan, this, ros::TransportHints().tcpNoDelay());
  }

  bool done() const { return done_; }

  void report() const {
    const double wall_s = std::chrono::duration<double>(end_ - start_).count();
    const double steps_per_s = steps_ / wall_s;
    std::vector<double> rt = roundtrip_us_;
    std::sort(rt.begin(), rt.end());
    const double median = rt[rt.size() / 2];
    const double p99 = rt[std::min(rt.size() - 1, static_cast<size_t>(0.99 * rt.size()))];
    const double sim_s = (last_stamp_ - first_stamp_).toSec();
    std::printf("lockstep through ROS topics (%d vehicle(s) on one clock): %d steps in %.3f s wall = "
                "%.0f steps/s (%.1fx real time), answer->next scan median %.1f us, p99 %.1f us, "
                "%d repeated scans ignored\n",
                vehicles_, steps_, wall_s, steps_per_s, sim_s / wall_s, median, p99, repeats_);
    const char* name = bench_name_.c_str();
    std::printf("BENCH {\"name\": \"%s.steps_per_s\", \"value\": %.1f, \"unit\": \"steps/s\"}\n", name,
                steps_per_s);
    if (vehicles_ > 1) {
      std::printf("BENCH {\"name\": \"%s.vehicle_steps_per_s\", \"value\": %.1f, \"unit\": \"steps/s\"}\n",
                  name, steps_per_s * vehicles_);
    }
    std::printf("BENCH {\"name\": \"%s.roundtrip_median\", \"value\": %.1f, \"unit\": \"us\"}\n", name, median);
    std::printf("BENCH {\"name\": \"%s.roundtrip_p99\", \"value\": %.1f, \"unit\": \"us\"}\n", name, p99);
    std::fflush(stdout);
  }

 private:
  void onScan(const sensor_msgs::LaserScan::ConstPtr& scan) {
    const Clock::time_point now = Clock::now();
    if (done_) return;
    // The sim re-sends its first observation until answered: answer a repeat, but time nothing.
    const bool repeat = received_ > 0 && scan->header.stamp <= last_stamp_;
    if (repeat) {
      ++repeats_;
    } else {
      ++received_;
      if (received_ == warmup_steps_ + 1) {
        start_ = now;
        first_stamp_ = scan->header.stamp;
      } else if (received_ > warmup_steps_ + 1) {
        roundtrip_us_.push_back(std::chrono::duration<double, std::micro>(now - sent_).count());
      }
      last_stamp_ = scan->header.stamp;
      if (received_ == warmup_steps_ + steps_ + 1) {
        end_ = now;
        done_ = true;
        return;
      }
    }
    msg_.header.stamp = scan->header.stamp;
    sent_ = Clock::now();
    pub_.publish(msg_);
  }

  int warmup_steps_;
  int steps_;
  std::string bench_name_;
  int vehicles_;
  int received_ = 0;
  int repeats_ = 0;
  bool done_ = false;
  ros::Time first_stamp_, last_stamp_;
  Clock::time_point start_, end_, sent_;
  std::vector<double> roundtrip_us_;
  geometry_msgs::TwistStamped msg_;
  ros::Publisher pub_;
  ros::Subscriber sub_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "bench_lockstep_client");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  const int steps = pnh.param("steps", 5000);
  const int warmup_steps = pnh.param("warmup_steps", 200);
  const int vehicles = pnh.param("vehicles", 1);
  const std::string bench_name = pnh.param<std::string>("bench_name", "sim.lockstep");
  if (steps < 10 || warmup_steps < 0 || vehicles < 1) {
    ROS_FATAL("bench_lockstep_client: need ~steps >= 10, ~warmup_steps >= 0 and ~vehicles >= 1");
    return 1;
  }
  EchoClient client(nh, warmup_steps, steps, bench_name, vehicles);
  // Spin by hand so the loop ends as soon as the last step arrives (no timer granularity).
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  while (ros::ok() && !client.done()) queue->callAvailable(ros::WallDuration(0.1));
  if (!client.done()) return 1;
  client.report();
  return 0;
}

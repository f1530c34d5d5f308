// uav_sim_node: one simulated multirotor in the node's namespace (see docs/ros_interface.md).
#include "sim_ros.hpp"

#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <csignal>
#include <exception>
#include <memory>

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  // Own SIGINT handling: roscpp's would shut rosconsole down before the final counters line.
  ros::init(argc, argv, "uav_sim", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::unique_ptr<uav_sim::SimRos> sim;
  try {
    sim = std::make_unique<uav_sim::SimRos>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("uav_sim_node: %s", e.what());
    return 1;
  }
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  while (ros::ok() && !g_stop) queue->callAvailable(ros::WallDuration(0.1));
  sim->logCounters("at shutdown");
  sim.reset();
  ros::shutdown();
  return 0;
}

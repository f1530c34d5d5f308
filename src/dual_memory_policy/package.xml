<?xml version="1.0"?>
<package format="2">
  <name>dual_memory_policy</name>
  <version>0.1.0</version>
  <description>Allocation-free Eigen inference of the dual-memory (LSTM + Transformer) navigation policy: ROS-free core, observation builder, replay tool and a 20 Hz roscpp policy node.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>uav_nav_msgs</depend>
  <depend>uav_nav_lcm</depend>
  <depend>uav_nav_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>eigen</build_depend>
  <build_depend>libssl-dev</build_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>uav_sim</test_depend>
  <test_depend>ppo_trainer</test_depend>
</package>

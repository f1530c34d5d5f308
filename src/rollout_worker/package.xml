<?xml version="1.0"?>
<package format="2">
  <name>rollout_worker</name>
  <version>0.1.0</version>
  <description>Headless fast-path rollout producer: N simulated corridors (uav_sim_core) stepped by the batched Eigen policy (dual_memory_policy_core) in one thread, streaming rollout chunks over LCM to ppo_trainer and hot-swapping announced weights. No ROS traffic.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>uav_sim</depend>
  <depend>dual_memory_policy</depend>
  <depend>uav_nav_lcm</depend>
  <build_depend>eigen</build_depend>
  <build_depend>libyaml-dev</build_depend>
  <test_depend>gtest</test_depend>
  <test_depend>ppo_trainer</test_depend>
</package>

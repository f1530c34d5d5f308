<?xml version="1.0"?>
<package format="2">
  <name>ppo_trainer</name>
  <version>0.1.0</version>
  <description>PyTorch model family, weight export and PPO training from LCM-streamed rollouts; ROS-free core with a thin rospy node.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>uav_nav_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>diagnostic_msgs</test_depend>  <!-- test/check_*.py read /diagnostics -->
  <test_depend>rosgraph_msgs</test_depend>  <!-- check_train_loop.py quotes the node's warnings -->
  <test_depend>uav_nav_lcm</test_depend>  <!-- lcm_interop_probe of test_lcm_interop.py -->
</package>

<?xml version="1.0"?>
<package format="2">
  <name>uav_sim</name>
  <version>0.1.0</version>
  <description>ODE multirotor corridor simulator: ROS-free core (uav_sim_core) and a thin roscpp node publishing lidar, odometry and tf2, tracking velocity setpoints like PX4 offboard.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>rosgraph_msgs</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>uav_nav_msgs</depend>
  <depend>uav_nav_lcm</depend>
  <depend>uav_nav_ros</depend>
  <depend>visualization_msgs</depend>
  <depend>dynamic_reconfigure</depend>
  <build_depend>eigen</build_depend>
  <build_depend>libode-dev</build_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>

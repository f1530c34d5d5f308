<?xml version="1.0"?>
<package format="2">
  <name>uav_nav_msgs</name>
  <version>0.1.0</version>
  <description>Messages and services shared by the UAV navigation stack, and its LCM types (lcm/, generated at build time into the C++ headers uavnav/*.hpp and the Python module uavnav). The C++ library of the LCM protocol is uav_nav_lcm.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>

<?xml version="1.0"?>
<package format="2">
  <name>uav_nav_ros</name>
  <version>0.1.0</version>
  <description>roscpp helpers shared by the nodes of the UAV navigation stack (header-only): the check for unknown private parameters.</description>
  <maintainer email="dev@example.org">uav_nav developers</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
</package>

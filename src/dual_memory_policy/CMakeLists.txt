cmake_minimum_required(VERSION 3.10)
project(dual_memory_policy)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS roscpp std_msgs std_srvs geometry_msgs sensor_msgs
  nav_msgs diagnostic_msgs tf2 tf2_ros uav_nav_msgs)
find_package(Eigen3 REQUIRED)
find_package(OpenSSL REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES dual_memory_policy_core
  DEPENDS EIGEN3)

# ---- dual_memory_policy_core: ROS-free (Eigen + OpenSSL) ---------------------------------------
# (sources added by the core section)

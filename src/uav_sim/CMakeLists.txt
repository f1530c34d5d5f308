cmake_minimum_required(VERSION 3.10)
project(uav_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS roscpp rosgraph_msgs std_msgs geometry_msgs sensor_msgs
  nav_msgs tf2 tf2_ros uav_nav_msgs)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED ode)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES uav_sim_core
  DEPENDS EIGEN3)

# ---- uav_sim_core: ROS-free (ODE + Eigen only) -------------------------------------------
add_library(uav_sim_core
  src/simulator.cpp
  src/batch_simulator.cpp
)
target_include_directories(uav_sim_core PUBLIC include ${EIGEN3_INCLUDE_DIRS} ${ODE_INCLUDE_DIRS})
target_link_libraries(uav_sim_core PUBLIC ${ODE_LIBRARIES})
target_compile_options(uav_sim_core PUBLIC ${ODE_CFLAGS_OTHER})

# ---- uav_sim_node: thin roscpp wrapper --------------------------------------------------------
# (node sources are added by the node section below)

cmake_minimum_required(VERSION 3.10)
project(uav_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS roscpp rosgraph_msgs std_msgs geometry_msgs sensor_msgs
  nav_msgs tf2 tf2_ros uav_nav_msgs uav_nav_lcm uav_nav_ros visualization_msgs dynamic_reconfigure)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED ode)

# dynamic_reconfigure of the node: ~world and ~lidar (headers uav_sim/Sim{World,Lidar}Config.h).
generate_dynamic_reconfigure_options(cfg/SimWorld.cfg cfg/SimLidar.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES uav_sim_core
  DEPENDS EIGEN3)

# ---- uav_sim_core: ROS-free (ODE + Eigen only) -------------------------------------------
add_library(uav_sim_core
  src/layout.cpp
  src/endpoints.cpp
  src/world.cpp
  src/quadrotor.cpp
  src/controller.cpp
  src/lidar.cpp
  src/reward.cpp
  src/simulator.cpp
  src/batch_simulator.cpp
  src/episode_schedule.cpp
  src/episode_metrics.cpp
  src/scene_markers.cpp
  src/episode_world.cpp
  src/ray_lidar.cpp
  src/slot_counter.cpp
  src/oracle_pilot.cpp
  src/oracle/response_model.cpp
  src/oracle/path_field.cpp
  src/oracle/mover_forecast.cpp
  src/oracle/plan_scorer.cpp
)
target_include_directories(uav_sim_core PUBLIC include ${EIGEN3_INCLUDE_DIRS} ${ODE_INCLUDE_DIRS})
target_include_directories(uav_sim_core PRIVATE src)
target_link_libraries(uav_sim_core PUBLIC ${ODE_LIBRARIES})
target_compile_options(uav_sim_core PUBLIC ${ODE_CFLAGS_OTHER})

# Headless throughput benchmark (a normal target; scripts/bench.sh runs it from devel/lib).
add_executable(bench_sim_headless bench/bench_headless.cpp)
target_link_libraries(bench_sim_headless uav_sim_core)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_uav_sim_core
    test/test_main.cpp
    test/test_controller.cpp
    test/test_lidar.cpp
    test/test_contact.cpp
    test/test_episode.cpp
    test/test_endpoints.cpp
    test/test_layout.cpp
    test/test_episode_metrics.cpp
    test/test_episode_schedule.cpp
    test/test_scene_markers.cpp
    test/test_episode_world.cpp
    test/test_ray_lidar.cpp
    test/test_slot_counter.cpp
    test/test_oracle_pilot.cpp
  )
  if(TARGET test_uav_sim_core)
    target_link_libraries(test_uav_sim_core uav_sim_core)
    target_include_directories(test_uav_sim_core PRIVATE src)  # the oracle's internal headers
  endif()
endif()

# ---- uav_sim_node: thin roscpp wrapper --------------------------------------------------------
# (node sources are added by the node section below)

# ---- uav_sim_node section (node, lockstep bench client, rostests) ---------------------------
add_library(uav_sim_ros src/node/sim_ros.cpp src/node/param_adapter.cpp src/node/vehicle_viz.cpp
  src/node/marker_conversion.cpp src/node/sim_reconfigure.cpp)
add_dependencies(uav_sim_ros ${PROJECT_NAME}_gencfg)
target_include_directories(uav_sim_ros PUBLIC src/node ${catkin_INCLUDE_DIRS})
target_link_libraries(uav_sim_ros PUBLIC uav_sim_core ${catkin_LIBRARIES})
add_dependencies(uav_sim_ros ${catkin_EXPORTED_TARGETS})

add_executable(uav_sim_node src/node/uav_sim_node.cpp)
target_link_libraries(uav_sim_node uav_sim_ros)

add_executable(bench_lockstep_client bench/bench_lockstep_client.cpp)
target_include_directories(bench_lockstep_client PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(bench_lockstep_client ${catkin_LIBRARIES})
add_dependencies(bench_lockstep_client ${catkin_EXPORTED_TARGETS})

catkin_install_python(PROGRAMS scripts/waypoint_pilot.py scripts/episode_monitor.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest_gtest(rostest_param_adapter test/param_adapter.test test/rostest_param_adapter.cpp)
  target_link_libraries(rostest_param_adapter uav_sim_ros)
  add_rostest(test/scan_rate.test)
  add_rostest(test/frames.test)
  add_rostest(test/reset_episode.test)
  add_rostest(test/lockstep.test)
  add_rostest(test/bad_setpoints.test)
  add_rostest(test/two_vehicles.test)
  add_rostest(test/lockstep_fleet.test)
  add_rostest(test/reconfigure.test)
  add_rostest_gtest(rostest_viz_markers test/viz_markers.test test/rostest_viz_markers.cpp)
  target_link_libraries(rostest_viz_markers uav_sim_ros)
endif()

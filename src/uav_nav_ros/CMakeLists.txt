cmake_minimum_required(VERSION 3.10)
project(uav_nav_ros)

# roscpp helpers shared by the nodes (uav_sim_node, policy_node), which do not depend on each
# other. Header-only: nothing to build but the test (C++17 like its consumers, -Wall -Wextra).
find_package(catkin REQUIRED COMPONENTS roscpp)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp)

install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest_gtest(rostest_unknown_params test/unknown_params.test test/rostest_unknown_params.cpp)
  target_compile_features(rostest_unknown_params PRIVATE cxx_std_17)
  target_compile_options(rostest_unknown_params PRIVATE -Wall -Wextra)
  target_include_directories(rostest_unknown_params PRIVATE include ${catkin_INCLUDE_DIRS})
  target_link_libraries(rostest_unknown_params ${catkin_LIBRARIES})
endif()

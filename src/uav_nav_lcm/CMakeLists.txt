cmake_minimum_required(VERSION 3.10)
project(uav_nav_lcm)

# C++17 and -Wall -Wextra for the library, the probe and the gtest (the build type comes from
# scripts/build.sh, Release).
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

# uav_nav_msgs only for its generated LCM types (uavnav/*.hpp in its devel include dir) and the
# target that generates them (in uav_nav_msgs_EXPORTED_TARGETS): no ROS headers here.
find_package(catkin REQUIRED COMPONENTS uav_nav_msgs)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_library(LCM_LIBRARY lcm)
if(NOT LCM_LIBRARY)
  message(FATAL_ERROR "liblcm (Debian liblcm-dev) not found: run scripts/setup.sh")
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES uav_nav_lcm
  CATKIN_DEPENDS uav_nav_msgs)

# ---- uav_nav_lcm: producer side of the LCM protocol (docs/lcm_protocol.md) -------------------
# HMAC envelopes (OpenSSL), sealed publishing, ChunkWriter, announce receiver and follower, status
# reporter, weight blob assembler, the end-reason and reward-term rules, wall_throttle, hex.
add_library(uav_nav_lcm
  src/envelope.cpp
  src/sealed_publisher.cpp
  src/chunk_writer.cpp
  src/announce_receiver.cpp
  src/announce_follower.cpp
  src/blob_assembler.cpp
  src/producer_status.cpp)
target_include_directories(uav_nav_lcm PUBLIC include ${uav_nav_msgs_INCLUDE_DIRS})
target_link_libraries(uav_nav_lcm ${LCM_LIBRARY} OpenSSL::Crypto Threads::Threads)
add_dependencies(uav_nav_lcm ${catkin_EXPORTED_TARGETS})  # lcm-gen (uav_nav_msgs_lcm) first

# Test tool of the Python/C++ interop pytest (src/ppo_trainer/test/test_lcm_interop.py).
add_executable(lcm_interop_probe src/lcm_interop_probe.cpp)
target_link_libraries(lcm_interop_probe uav_nav_lcm)

install(TARGETS uav_nav_lcm lcm_interop_probe
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_uav_nav_lcm
    test/test_main.cpp
    test/test_envelope.cpp
    test/test_chunk_writer.cpp
    test/test_announce_receiver.cpp
    test/test_announce_follower.cpp
    test/test_blob_assembler.cpp
    test/test_producer_status.cpp
    test/test_end_reason.cpp
    test/test_reward_terms.cpp)
  if(TARGET test_uav_nav_lcm)
    target_link_libraries(test_uav_nav_lcm uav_nav_lcm)
  endif()
endif()

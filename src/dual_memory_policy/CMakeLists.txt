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
find_package(nlohmann_json 3 REQUIRED)

add_library(dual_memory_policy_core
  src/core/model_config.cpp
  src/core/weight_file.cpp
  src/core/policy.cpp
  src/core/sampler.cpp
  src/core/observation.cpp
)
target_include_directories(dual_memory_policy_core PUBLIC include)
target_include_directories(dual_memory_policy_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIRS})
target_link_libraries(dual_memory_policy_core PUBLIC OpenSSL::Crypto PRIVATE nlohmann_json::nlohmann_json)
# The inference kernels are built with AVX2/FMA (x86-64-v3, present on every machine this runs
# on) and a 1 MiB Eigen stack limit, so that Eigen's GEMM keeps its packing buffers (<= ~400 KB
# here) on the stack: the batched step allocates nothing. Both stay PRIVATE: a consumer built
# with other Eigen settings only ever calls the out-of-line API (PolicyBatch's constructor,
# destructor and step live in policy.cpp), and -Bsymbolic-functions keeps the library bound to
# its own Eigen kernels even when a consumer instantiates the same templates differently.
set(DMP_KERNEL_OPTIONS -O3 -march=x86-64-v3)
set(DMP_KERNEL_DEFINITIONS EIGEN_STACK_ALLOCATION_LIMIT=1048576)
target_compile_options(dual_memory_policy_core PRIVATE ${DMP_KERNEL_OPTIONS})
target_compile_definitions(dual_memory_policy_core PRIVATE ${DMP_KERNEL_DEFINITIONS})
target_link_options(dual_memory_policy_core PRIVATE -Wl,-Bsymbolic-functions)

add_executable(policy_replay src/tools/policy_replay.cpp)
target_link_libraries(policy_replay dual_memory_policy_core)

install(TARGETS dual_memory_policy_core policy_replay
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

# ---- policy_node section: thin roscpp wrapper, its ROS-free logic test, integration rostests ----
add_library(dual_memory_policy_ros
  src/node/node_logic.cpp
  src/node/policy_params.cpp
  src/node/policy_ros.cpp)
target_include_directories(dual_memory_policy_ros PUBLIC src/node ${catkin_INCLUDE_DIRS})
target_link_libraries(dual_memory_policy_ros PUBLIC dual_memory_policy_core ${catkin_LIBRARIES})
add_dependencies(dual_memory_policy_ros ${catkin_EXPORTED_TARGETS})

add_executable(policy_node src/node/policy_node.cpp)
target_link_libraries(policy_node dual_memory_policy_ros)
install(TARGETS policy_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # node_logic has no ROS headers; this gtest needs no master.
  catkin_add_gtest(test_node_logic test/test_node_logic.cpp src/node/node_logic.cpp)
  target_include_directories(test_node_logic PRIVATE src/node)
  target_link_libraries(test_node_logic dual_memory_policy_core gtest_main)
  # The cross-package rostests of policy_node live in the repository's top-level test/
  # (scripts/run_tests.sh runs them with `rostest <file>`).
endif()

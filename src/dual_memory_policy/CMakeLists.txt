cmake_minimum_required(VERSION 3.10)
project(dual_memory_policy)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS roscpp std_msgs std_srvs geometry_msgs sensor_msgs
  nav_msgs diagnostic_msgs tf2 tf2_ros uav_nav_msgs uav_nav_lcm uav_nav_ros visualization_msgs
  dynamic_reconfigure)
find_package(Eigen3 REQUIRED)
find_package(OpenSSL REQUIRED)

# dynamic_reconfigure of policy_node: enabled, action_scale (header dual_memory_policy/PolicyNodeConfig.h).
generate_dynamic_reconfigure_options(cfg/PolicyNode.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES dual_memory_policy_core
  DEPENDS EIGEN3)

# ---- dual_memory_policy_core: ROS-free (Eigen + OpenSSL) ---------------------------------------
find_package(nlohmann_json 3 REQUIRED)

add_library(dual_memory_policy_core
  src/core/attention_layer.cpp
  src/core/linear.cpp
  src/core/model_config.cpp
  src/core/weight_file.cpp
  src/core/policy.cpp
  src/core/sampler.cpp
  src/core/observation.cpp
)
target_include_directories(dual_memory_policy_core PUBLIC include)
# uav_nav_lcm/hex.hpp only (header-only): the core links nothing of uav_nav_lcm.
target_include_directories(dual_memory_policy_core PRIVATE ${uav_nav_lcm_INCLUDE_DIRS})
target_include_directories(dual_memory_policy_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIRS})
target_link_libraries(dual_memory_policy_core PUBLIC OpenSSL::Crypto PRIVATE nlohmann_json::nlohmann_json)
# The kernels (linear.cpp, attention_layer.cpp) are AVX2/FMA (x86-64-v3, present on every
# machine this runs on). The flags stay PRIVATE: a consumer built with other Eigen settings
# only calls the out-of-line API (PolicyBatch's constructor, destructor and step live in the
# core), and -Bsymbolic-functions keeps the library bound to its own Eigen instantiations even
# when a consumer instantiates the same templates differently.
set(DMP_KERNEL_OPTIONS -O3 -march=x86-64-v3)
target_compile_options(dual_memory_policy_core PRIVATE ${DMP_KERNEL_OPTIONS})
target_link_options(dual_memory_policy_core PRIVATE -Wl,-Bsymbolic-functions)

add_executable(policy_replay src/tools/policy_replay.cpp)
target_link_libraries(policy_replay dual_memory_policy_core)

install(TARGETS dual_memory_policy_core policy_replay
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

# ---- reference weight files for the tests and the benchmark ---------------------------------------
# Two per variant/fusion (seeds 7 and 8), from the torch exporter (random parity init), made by
# every build, and the torch reference of swaps between the two mid-episode
# (test_policy_continue.cpp): the trainer's own maths (ppo_trainer.model and .ppo, which imports
# the generated uavnav LCM types) for a chunk that starts at a swap.
set(DMP_TEST_DATA ${CMAKE_CURRENT_BINARY_DIR}/test_data)
set(DMP_TRAINER_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../ppo_trainer/src)
set(DMP_TRAINER_PY
  ${DMP_TRAINER_SRC}/ppo_trainer/export.py
  ${DMP_TRAINER_SRC}/ppo_trainer/model.py
  ${DMP_TRAINER_SRC}/ppo_trainer/weights.py)
set(DMP_TEST_FILES)
set(DMP_SWAP_CASES)
foreach(model mlp lstm transformer dual_gate dual_sum dual_concat)
  if(model MATCHES "^dual_(.*)$")
    set(args --variant dual --fusion ${CMAKE_MATCH_1})
  else()
    set(args --variant ${model})
  endif()
  foreach(seed 7 8)
    if(seed EQUAL 7)
      set(name ${model}.uavw)
    else()
      set(name ${model}_seed${seed}.uavw)
    endif()
    add_custom_command(OUTPUT ${DMP_TEST_DATA}/${name}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${DMP_TEST_DATA}
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${DMP_TRAINER_SRC}
              ${PYTHON_EXECUTABLE} -m ppo_trainer.export ${args} --init random --seed ${seed}
              --out ${DMP_TEST_DATA}/${name}
      DEPENDS ${DMP_TRAINER_PY}
      COMMENT "exporting reference weights ${name} with ppo_trainer.export")
    list(APPEND DMP_TEST_FILES ${DMP_TEST_DATA}/${name})
  endforeach()
  set(cases ${DMP_TEST_DATA}/swap_${model}_in.npy ${DMP_TEST_DATA}/swap_${model}_out.npy)
  add_custom_command(OUTPUT ${cases}
    COMMAND ${CMAKE_COMMAND} -E env
            PYTHONPATH=${DMP_TRAINER_SRC}:${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}
            ${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test/torch_swap_cases.py
            ${DMP_TEST_DATA}/${model}.uavw ${DMP_TEST_DATA}/${model}_seed8.uavw ${DMP_TEST_DATA}/swap_${model}
    DEPENDS ${DMP_TEST_DATA}/${model}.uavw ${DMP_TEST_DATA}/${model}_seed8.uavw
            ${CMAKE_CURRENT_SOURCE_DIR}/test/torch_swap_cases.py ${DMP_TRAINER_SRC}/ppo_trainer/ppo.py
            ${DMP_TRAINER_SRC}/ppo_trainer/model.py
    COMMENT "computing the torch reference of weight swaps mid-episode (${model})")
  list(APPEND DMP_SWAP_CASES ${cases})
endforeach()
# log N(u; mean, sigma) cases computed by torch.distributions.Normal
set(DMP_LOGPROB_CASES ${DMP_TEST_DATA}/torch_logprob_cases.txt)
add_custom_command(OUTPUT ${DMP_LOGPROB_CASES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${DMP_TEST_DATA}
  COMMAND ${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test/torch_logprob_cases.py ${DMP_LOGPROB_CASES}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/torch_logprob_cases.py
  COMMENT "computing log-prob cases with torch")
add_custom_target(dual_memory_policy_test_data ALL DEPENDS ${DMP_TEST_FILES} ${DMP_LOGPROB_CASES}
  ${DMP_SWAP_CASES})
add_dependencies(dual_memory_policy_test_data uav_nav_msgs_lcm)  # ppo_trainer.ppo imports uavnav

# Per-step latency per variant and the per-env cost of 16 streams; `make bench` runs it.
add_executable(bench_policy bench/bench_policy.cpp)
target_link_libraries(bench_policy dual_memory_policy_core)
target_compile_definitions(bench_policy PRIVATE DMP_WEIGHTS_DIR="${DMP_TEST_DATA}")
add_dependencies(bench_policy dual_memory_policy_test_data)

# ---- tests of the core (gtest, no ROS) ------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  foreach(t test_policy_parity test_weight_file_errors test_sampler test_observation
            test_policy_swap test_policy_continue)
    catkin_add_gtest(${t} test/${t}.cpp)
    target_link_libraries(${t} dual_memory_policy_core gtest_main)
    target_compile_definitions(${t} PRIVATE DMP_TEST_DATA_DIR="${DMP_TEST_DATA}")
    add_dependencies(${t} dual_memory_policy_test_data)
  endforeach()
  target_link_libraries(test_weight_file_errors nlohmann_json::nlohmann_json)

  # The allocation test compiles the core's sources itself, with Eigen's runtime malloc guard
  # armed (EIGEN_RUNTIME_NO_MALLOC, asserts kept on), and counts every malloc of the process.
  catkin_add_gtest(test_policy_allocation test/test_policy_allocation.cpp src/core/linear.cpp
    src/core/attention_layer.cpp
    src/core/model_config.cpp src/core/weight_file.cpp src/core/policy.cpp)
  target_include_directories(test_policy_allocation PRIVATE include ${uav_nav_lcm_INCLUDE_DIRS})
  target_include_directories(test_policy_allocation SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIRS})
  target_link_libraries(test_policy_allocation OpenSSL::Crypto nlohmann_json::nlohmann_json gtest_main)
  target_compile_options(test_policy_allocation PRIVATE ${DMP_KERNEL_OPTIONS} -UNDEBUG)
  target_compile_definitions(test_policy_allocation PRIVATE EIGEN_RUNTIME_NO_MALLOC
    DMP_TEST_DATA_DIR="${DMP_TEST_DATA}")
  add_dependencies(test_policy_allocation dual_memory_policy_test_data)
endif()

# ---- policy_node: thin roscpp wrapper, its ROS-free logic test, integration rostests -------------
# experience_streamer, stream_producer: the LCM producer of ~stream (the uav_nav_lcm package).
set(DMP_NODE_LOGIC_SOURCES  # ROS-free: the gtest test_node_logic compiles them too
  src/node/node_logic.cpp
  src/node/scan_sync.cpp
  src/node/sensor_watch.cpp
  src/node/answer_rules.cpp
  src/node/diagnostic_fields.cpp
  src/node/loaded_policy.cpp)
add_library(dual_memory_policy_ros
  ${DMP_NODE_LOGIC_SOURCES}
  src/node/experience_streamer.cpp
  src/node/stream_producer.cpp
  src/node/policy_params.cpp
  src/node/ros_conversions.cpp
  src/node/policy_ros.cpp)
target_include_directories(dual_memory_policy_ros PUBLIC src/node ${catkin_INCLUDE_DIRS})
target_link_libraries(dual_memory_policy_ros PUBLIC dual_memory_policy_core uav_nav_lcm ${catkin_LIBRARIES})
add_dependencies(dual_memory_policy_ros ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_gencfg)
# ~lcm_key_file defaults to the key scripts/setup.sh makes in the repository.
get_filename_component(DMP_REPO_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
target_compile_definitions(dual_memory_policy_ros PUBLIC
  DMP_DEFAULT_LCM_KEY_FILE="${DMP_REPO_ROOT}/config/lcm_hmac.key")

add_executable(policy_node src/node/policy_node.cpp)
target_link_libraries(policy_node dual_memory_policy_ros)
install(TARGETS policy_node RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
catkin_install_python(PROGRAMS scripts/static_tf.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The node's decisions have no ROS headers; this gtest needs no master. (uav_nav_lcm: the
  # stream's StepOutcome in scan_sync.hpp, the announces in loaded_policy.hpp.)
  catkin_add_gtest(test_node_logic test/test_node_logic.cpp test/test_scan_sync.cpp
    test/test_sensor_watch.cpp test/test_answer_rules.cpp test/test_diagnostic_fields.cpp
    ${DMP_NODE_LOGIC_SOURCES})
  target_include_directories(test_node_logic PRIVATE src/node)
  target_link_libraries(test_node_logic dual_memory_policy_core uav_nav_lcm gtest_main)
  target_compile_definitions(test_node_logic PRIVATE DMP_TEST_DATA_DIR="${DMP_TEST_DATA}")
  add_dependencies(test_node_logic dual_memory_policy_test_data)
  # The training producer's logic (experience_streamer has no ROS headers either).
  catkin_add_gtest(test_experience_stream test/test_experience_stream.cpp
    src/node/experience_streamer.cpp src/node/node_logic.cpp)
  target_include_directories(test_experience_stream PRIVATE src/node)
  target_link_libraries(test_experience_stream dual_memory_policy_core uav_nav_lcm gtest_main)
  target_compile_definitions(test_experience_stream PRIVATE DMP_TEST_DATA_DIR="${DMP_TEST_DATA}")
  add_dependencies(test_experience_stream dual_memory_policy_test_data)
  # The cross-package rostests of policy_node live in the repository's top-level test/ and are
  # run by scripts/run_tests.sh with `rostest <file>` (not add_rostest: that would run them twice).
  # Their check nodes and weight exporter get devel-space relays here, so that the .test files
  # can name them as pkg="dual_memory_policy" nodes and they run with this build's Python.
  catkin_install_python(PROGRAMS
    ../../test/export_test_weights.py
    ../../test/check_setpoint_format.py
    ../../test/check_policy_safety.py
    ../../test/check_policy_reload.py
    ../../test/check_policy_lockstep.py
    ../../test/check_policy_reconfigure.py
    ../../test/check_vehicle.py
    ../../test/check_fleet.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

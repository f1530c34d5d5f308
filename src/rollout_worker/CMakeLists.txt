cmake_minimum_required(VERSION 3.10)
project(rollout_worker)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

# Only the three ROS-free cores (uav_sim_core, dual_memory_policy_core, uav_nav_lcm): the worker
# sends no ROS traffic and includes no ROS header.
find_package(catkin REQUIRED COMPONENTS uav_sim dual_memory_policy uav_nav_lcm)
find_package(Eigen3 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML REQUIRED yaml-0.1)
find_library(LCM_LIBRARY lcm)
if(NOT LCM_LIBRARY)
  message(FATAL_ERROR "liblcm (Debian liblcm-dev) not found: run scripts/setup.sh")
endif()

catkin_package()

# The worker class and its parameters, shared by the executable and the tests.
add_library(rollout_worker_lib STATIC src/worker.cpp src/params.cpp src/episodes_csv.cpp src/demo_file.cpp)
target_include_directories(rollout_worker_lib PUBLIC src ${catkin_INCLUDE_DIRS} ${YAML_INCLUDE_DIRS})
target_include_directories(rollout_worker_lib SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIRS})
target_link_libraries(rollout_worker_lib PUBLIC ${catkin_LIBRARIES} ${LCM_LIBRARY} ${YAML_LIBRARIES})
add_dependencies(rollout_worker_lib ${catkin_EXPORTED_TARGETS})

add_executable(rollout_worker src/rollout_worker.cpp)
target_link_libraries(rollout_worker rollout_worker_lib)

# The privileged scripted pilot on fixed episodes (a research tool: uav_sim/oracle_pilot.hpp).
add_executable(oracle_pilot src/oracle_pilot_main.cpp)
target_link_libraries(oracle_pilot rollout_worker_lib)
target_compile_definitions(oracle_pilot PRIVATE
  ORACLE_DEFAULT_CONFIG="${CMAKE_CURRENT_SOURCE_DIR}/config/rollout_worker.yaml")

install(TARGETS rollout_worker RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---- weight files for the tests: the untrained (fresh init) policy of each memory variant --------
set(RW_TEST_DATA ${CMAKE_CURRENT_BINARY_DIR}/test_data)
set(RW_TRAINER_SRC ${CMAKE_CURRENT_SOURCE_DIR}/../ppo_trainer/src)
set(RW_TEST_FILES)
foreach(variant dual lstm mlp)
  foreach(version 0 1)
    set(out ${RW_TEST_DATA}/${variant}_v${version}.uavw)
    add_custom_command(OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${RW_TEST_DATA}
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${RW_TRAINER_SRC}
              ${PYTHON_EXECUTABLE} -m ppo_trainer.export --variant ${variant} --init fresh
              --seed ${version} --policy-version ${version} --out ${out}
      DEPENDS ${RW_TRAINER_SRC}/ppo_trainer/export.py ${RW_TRAINER_SRC}/ppo_trainer/model.py
              ${RW_TRAINER_SRC}/ppo_trainer/weights.py
      COMMENT "exporting test weights ${variant}_v${version}.uavw")
    list(APPEND RW_TEST_FILES ${out})
  endforeach()
endforeach()
add_custom_target(rollout_worker_test_data ALL DEPENDS ${RW_TEST_FILES})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_rollout_worker test/test_main.cpp test/test_worker.cpp test/test_params.cpp)
  if(TARGET test_rollout_worker)
    target_link_libraries(test_rollout_worker rollout_worker_lib)
    target_compile_definitions(test_rollout_worker PRIVATE RW_TEST_DATA_DIR="${RW_TEST_DATA}"
      RW_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/config")
    add_dependencies(test_rollout_worker rollout_worker_test_data)
  endif()
endif()

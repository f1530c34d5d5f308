cmake_minimum_required(VERSION 3.10)
project(uav_nav_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)
add_message_files(FILES EpisodeStep.msg TrainerStats.msg)
add_service_files(FILES ResetEpisode.srv ReloadWeights.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)
catkin_package(INCLUDE_DIRS include LIBRARIES uav_nav_lcm
  CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)

# ---- LCM types (lcm/*.lcm), generated at build time, never checked in -----------------------
# C++ with Debian's lcm-gen (matches Debian's liblcm); Python with the PyPI wheel's lcm-gen in the
# venv beside PYTHON_EXECUTABLE (Debian 1.3.1's Python output for boolean arrays is a lazy map).
get_filename_component(_py_bin_dir "${PYTHON_EXECUTABLE}" DIRECTORY)
find_program(LCM_GEN_CPP lcm-gen PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LCM_GEN_PY lcm-gen PATHS "${_py_bin_dir}" NO_DEFAULT_PATH)
if(NOT LCM_GEN_CPP)
  message(FATAL_ERROR "lcm-gen (Debian liblcm-bin) not found in /usr/bin: run scripts/setup.sh")
endif()
if(NOT LCM_GEN_PY)
  message(FATAL_ERROR "lcm-gen of the lcm wheel not found beside ${PYTHON_EXECUTABLE}: run scripts/setup.sh")
endif()

set(LCM_TYPES signed_envelope rollout_chunk policy_announce policy_blob_piece producer_status)
set(_lcm_cpp_dir "${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION}")
set(_lcm_py_dir "${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_PYTHON_DESTINATION}")
# One lcm-gen call per language for all types: lcm-gen rewrites the package __init__.py, so
# separate calls running in parallel would race on it.
set(_lcm_srcs)
set(_lcm_outputs)
foreach(t ${LCM_TYPES})
  list(APPEND _lcm_srcs "${CMAKE_CURRENT_SOURCE_DIR}/lcm/${t}.lcm")
  list(APPEND _lcm_outputs "${_lcm_cpp_dir}/uavnav/${t}.hpp" "${_lcm_py_dir}/uavnav/${t}.py")
endforeach()
add_custom_command(
  OUTPUT ${_lcm_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_lcm_cpp_dir}" "${_lcm_py_dir}"
  COMMAND ${CMAKE_COMMAND} -E remove -f "${_lcm_py_dir}/uavnav/__init__.py"
  COMMAND ${LCM_GEN_CPP} -x --cpp-hpath "${_lcm_cpp_dir}" ${_lcm_srcs}
  COMMAND ${LCM_GEN_PY} -p --ppath "${_lcm_py_dir}" ${_lcm_srcs}
  DEPENDS ${_lcm_srcs}
  COMMENT "lcm-gen: ${LCM_TYPES}")
add_custom_target(uav_nav_msgs_lcm ALL DEPENDS ${_lcm_outputs})

# ---- uav_nav_lcm: producer side of the LCM protocol (docs/lcm_protocol.md) -------------------
# HMAC envelopes (OpenSSL), sealed publishing, ChunkWriter, announce receiver and follower, status
# reporter, the end-reason and reward-term rules; no ROS headers.
find_package(OpenSSL REQUIRED)
find_library(LCM_LIBRARY lcm)
if(NOT LCM_LIBRARY)
  message(FATAL_ERROR "liblcm (Debian liblcm-dev) not found: run scripts/setup.sh")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Threads REQUIRED)
add_library(uav_nav_lcm src/envelope.cpp src/sealed_publisher.cpp src/chunk_writer.cpp src/announce_receiver.cpp
  src/announce_follower.cpp src/producer_status.cpp)
target_include_directories(uav_nav_lcm PUBLIC include "${_lcm_cpp_dir}")
target_compile_options(uav_nav_lcm PRIVATE -Wall -Wextra)
target_link_libraries(uav_nav_lcm ${LCM_LIBRARY} OpenSSL::Crypto Threads::Threads)
add_dependencies(uav_nav_lcm uav_nav_msgs_lcm)

add_executable(lcm_interop_probe src/lcm_interop_probe.cpp)
target_compile_options(lcm_interop_probe PRIVATE -Wall -Wextra)
target_link_libraries(lcm_interop_probe uav_nav_lcm)

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_uav_nav_lcm test/test_main.cpp test/test_envelope.cpp test/test_chunk_writer.cpp
    test/test_announce_receiver.cpp test/test_announce_follower.cpp test/test_producer_status.cpp
    test/test_end_reason.cpp test/test_reward_terms.cpp)
  if(TARGET test_uav_nav_lcm)
    target_compile_options(test_uav_nav_lcm PRIVATE -Wall -Wextra)
    target_link_libraries(test_uav_nav_lcm uav_nav_lcm)
  endif()
endif()

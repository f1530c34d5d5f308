cmake_minimum_required(VERSION 3.10)
project(uav_nav_msgs)
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)
add_message_files(FILES EpisodeStep.msg TrainerStats.msg)
add_service_files(FILES ResetEpisode.srv ReloadWeights.srv)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

# ---- LCM types (lcm/*.lcm), generated at build time, never checked in -----------------------
# C++ with Debian's lcm-gen (matches Debian's liblcm); Python with the PyPI wheel's lcm-gen in the
# venv beside PYTHON_EXECUTABLE (Debian 1.3.1's Python output for boolean arrays is a lazy map).
# The C++ headers (uavnav/*.hpp) land in the devel include dir, which the message generation
# already exports; the target uav_nav_msgs_lcm is exported below, so that every package that
# depends on uav_nav_msgs (uav_nav_lcm first) can order itself after it through
# catkin_EXPORTED_TARGETS.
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

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs
  EXPORTED_TARGETS uav_nav_msgs_lcm)

# Top level of the catkin workspace whose source space this is (catkin_make -C catkin_ws --source
# src): catkin's own toplevel.cmake, looked up where catkin is installed rather than linked by an
# absolute path (catkin_init_workspace's symlink breaks when catkin lives elsewhere).
cmake_minimum_required(VERSION 3.0.2)
project(Project)

string(REPLACE ":" ";" _catkin_env_prefixes "$ENV{CMAKE_PREFIX_PATH}")
find_file(CATKIN_TOPLEVEL_CMAKE toplevel.cmake
  PATHS ${CMAKE_PREFIX_PATH} ${_catkin_env_prefixes} /opt/ros/$ENV{ROS_DISTRO} /usr
  PATH_SUFFIXES share/catkin/cmake
  NO_DEFAULT_PATH)
if(NOT CATKIN_TOPLEVEL_CMAKE)
  message(FATAL_ERROR "catkin's toplevel.cmake not found (Debian: package catkin; ROS: source /opt/ros/<distro>/setup.bash)")
endif()
include(${CATKIN_TOPLEVEL_CMAKE})

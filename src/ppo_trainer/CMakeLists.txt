cmake_minimum_required(VERSION 3.10)
project(ppo_trainer)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

# ---- ppo_trainer_node: the rospy wrapper of the trainer (docs/training_ros.md) ----------------
catkin_install_python(PROGRAMS nodes/ppo_trainer_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

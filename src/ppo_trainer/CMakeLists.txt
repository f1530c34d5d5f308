cmake_minimum_required(VERSION 3.10)
project(ppo_trainer)
find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

# ---- ppo_trainer_node: the rospy wrapper of the trainer (docs/training_ros.md) ----------------
catkin_install_python(PROGRAMS nodes/ppo_trainer_node nodes/ppo_eval_node nodes/record_flight
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
if(CATKIN_ENABLE_TESTING)
  # The check node of test/train_loop.test (top-level test/, run by scripts/run_tests.sh) gets
  # a devel-space relay, so the .test file names it as a ppo_trainer node.
  catkin_install_python(PROGRAMS ../../test/check_train_loop.py ../../test/check_eval_paths.py
    ../../test/check_bag_report.py
    DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

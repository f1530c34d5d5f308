"""The observation layout's size and version (docs/design.md, observation v3), for the Python side.

The vector itself is built in one place, the C++ core (dual_memory_policy/observation.hpp):
360 lidar bins / 5 m, velocity in base_stabilized / action limits (3), unit gravity in base_link
(3), vehicle-to-goal offset in base_stabilized / 2 m per axis, clipped to [-1, 1] (3),
min(goal distance, 30 m) / 30 m (1),
altitude / 5 m (1). Weight files name the version they were trained on.
"""

OBS_VERSION = 3
GOAL_OFFSET_SCALE_M = (2.0, 2.0, 2.0)
LIDAR_BINS = 360  # the first LIDAR_BINS inputs are the lidar; the rest the vehicle and goal state
OBS_DIM = 371

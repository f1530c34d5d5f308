"""The observation layout's size and versions (docs/design.md, observation), for the Python side.

The vector itself is built in one place, the C++ core (dual_memory_policy/observation.hpp):
360 lidar bins in [0, 1] (v4: log(range / 0.25 m) / log(20); v3: range / 5 m), velocity in
base_stabilized / action limits (3), unit gravity in base_link (3), vehicle-to-goal offset in
base_stabilized / 2 m per axis, clipped to [-1, 1] (3), min(goal distance, 30 m) / 30 m (1),
altitude / 5 m (1). Weight files name the version they were trained on, and the producers
build each file's own version; new models are OBS_VERSION.
"""

OBS_VERSION = 4
OLDEST_OBS_VERSION = 3  # the oldest version the C++ builder and the readers still accept
GOAL_OFFSET_SCALE_M = (2.0, 2.0, 2.0)
LIDAR_BINS = 360  # the first LIDAR_BINS inputs are the lidar; the rest the vehicle and goal state
OBS_DIM = 371

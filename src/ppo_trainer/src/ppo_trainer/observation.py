"""The observation layout's size and version (docs/design.md, observation v2), for the Python side.

The vector itself is built in one place, the C++ core (dual_memory_policy/observation.hpp):
360 lidar bins / 5 m, velocity in base_stabilized / action limits (3), unit gravity in base_link
(3), unit vector to the goal in base_stabilized (3), min(goal distance, 30 m) / 30 m (1),
altitude / 5 m (1). Weight files name the version they were trained on.
"""

OBS_VERSION = 2
OBS_DIM = 371

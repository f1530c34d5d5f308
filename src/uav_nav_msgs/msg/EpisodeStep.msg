# One control step of a simulated episode (DESIGN 4.1/4.4). Published by uav_sim_node once per
# control step, stamped with the stamp of the scan it belongs to (the observation after the step).
# reward and its terms are those of the transition that led to this scan (raw, unscaled).
# step 0 is the first observation of an episode: reward 0, no flags.
Header header
uint32 episode_id
uint32 step
int32 layout_id
float64 reward
float64 reward_goal
float64 reward_collision
float64 reward_stability
float64 reward_smoothness
float64 reward_progress
bool collided        # a new contact event in this step
bool crashed
bool reached_goal
bool out_of_bounds
bool terminated      # crashed, reached_goal or out_of_bounds: no bootstrap
bool truncated       # T_max reached: bootstrap from this observation's value
uint8 outcome        # why the episode ended at this step, 0 while it goes on: uav_sim::EpisodeOutcome
                     # (1 success, 2 crashed_floor, 3 crashed_tilt, 4 crashed_press, 5 crashed_nonfinite,
                     # 6 out_back, 7 out_front, 8 out_roof, 9 out_side, 10 timeout; docs/simulator.md)
geometry_msgs/Point goal   # in map

# ppo_trainer_node publishes one per PPO update on ~stats (docs/training_ros.md). Raw rewards;
# the full row of every update is in <out_dir>/logs/updates.csv.
Header header
uint32 update                 # updates done so far (this one included)
uint32 policy_version         # the version this update exported and announced
uint64 steps                  # training steps so far
uint32 batch_steps            # steps in this update's batch
float64 steps_per_s           # training steps per wall second since the previous update (collection + update)
float64 update_s              # wall time of the update itself
float64 collect_steps_per_s   # batch_steps / (time since the previous update - update_s): the producers' rate
uint32 episodes               # episodes finished since the previous update
float64 success_rate          # of those episodes (NaN if none)
float64 mean_return           # of those episodes, raw (NaN if none)
float64 approx_kl
float64 entropy
float64 explained_variance
float64 max_logprob_diff      # trainer vs producers before the first gradient step (DESIGN 4.5: <= 1e-4)
uint32 producers
uint64 chunks_received
# dropped or missing (cumulative, docs/lcm_protocol.md)
uint64 lost
uint64 duplicates
uint64 stale
uint64 bad_tag
uint64 decode_failures
uint64 wrong_session
uint64 overflow
uint64 context_gaps

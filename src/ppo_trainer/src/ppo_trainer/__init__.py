"""ppo_trainer: the policy model family, its weight file, and PPO training. Imports no rospy."""

__version__ = "0.1.0"

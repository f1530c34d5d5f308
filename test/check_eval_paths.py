#!/usr/bin/env python3
"""rostest check (eval_paths.test): the ROS path of the evaluation (ppo_eval_node's rows from
uav_sim_node + policy_node) against the fast path (ppo_trainer.evaluate.run_worker, the C++
rollout worker with one environment) on the same weights, layouts and seeds: the same outcome
per episode, and the same steps, collisions, end position and return (both run the same
simulator and the same one-stream policy arithmetic on bit-identical observations)."""
import os
import tempfile
import time
import unittest

import rospy
import rostest

from ppo_trainer import evaluate as ev

COMPARED = ("end_x", "end_y", "end_z", "return", "reward_goal", "reward_collision", "reward_stability",
            "reward_smoothness", "reward_progress", "start_goal_m", "goal_x", "goal_y", "goal_z")


class EvalPathsTest(unittest.TestCase):
    def test_ros_and_fast_path_give_the_same_outcome_per_episode(self) -> None:
        csv_path = rospy.get_param("~csv")
        eval_set = ev.EVAL_SETS[rospy.get_param("~set")]
        episodes, seed = int(rospy.get_param("~episodes")), int(rospy.get_param("~seed"))
        deadline = time.monotonic() + 200.0  # wall time: sim time only moves with the loop
        while not os.path.exists(csv_path) and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.2)
        self.assertTrue(os.path.exists(csv_path), f"ppo_eval_node wrote no rows to {csv_path}")
        ros_rows = ev.read_episodes_csv(csv_path)
        os.remove(csv_path)
        ev.check_plan(ros_rows, ev.episode_plan(eval_set, episodes, seed))

        weights = rospy.get_param("/uav0/policy/weights")
        with tempfile.TemporaryDirectory() as tmp:
            fast_rows = ev.run_worker(weights, eval_set, episodes, seed, os.path.join(tmp, "rows.csv"), envs=1,
                                      worker=ev.find_worker())
        self.assertEqual([r["outcome"] for r in ros_rows], [r["outcome"] for r in fast_rows])
        # The comparison means something only if the episodes differ: in length and end point
        # (an untrained policy may end every one the same way, e.g. out through the back).
        self.assertGreaterEqual(len({(r["steps"], r["end_x"]) for r in fast_rows}), 2,
                                "want episodes that end at different steps and places")
        # One assertion over every episode and field: rosunit's XML report drops subTest messages.
        mismatches = []
        for ros, fast in zip(ros_rows, fast_rows):
            if (ros["steps"], ros["collisions"]) != (fast["steps"], fast["collisions"]):
                mismatches.append(f"episode {ros['episode_id']}: steps, collisions {ros['steps']}, {ros['collisions']} "
                                  f"(ROS) against {fast['steps']}, {fast['collisions']} (fast)")
            for k in COMPARED:
                a, b = float(ros[k]), float(fast[k])
                if abs(a - b) > 1e-6 * (1 + abs(b)):
                    mismatches.append(f"episode {ros['episode_id']}: {k} {a!r} (ROS) against {b!r} (fast)")
        self.assertEqual(mismatches, [], "ROS and fast path differ:\n" + "\n".join(mismatches))


if __name__ == "__main__":
    rospy.init_node("check_eval_paths")
    rostest.rosrun("ppo_trainer", "eval_paths", EvalPathsTest)

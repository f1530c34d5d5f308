#!/usr/bin/env python3
"""rostest: /uav0/reset_episode switches layout and goal, puts the vehicle at the returned start,
refuses invalid layouts without dying, and replays a layout + seed identically."""
import math
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from uav_nav_msgs.msg import EpisodeStep
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest

from check_util import Collector

NS = "/uav0"


class TestResetEpisode(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_reset_episode")
        cls.episodes = Collector(NS + "/episode", EpisodeStep)
        cls.odoms = Collector(NS + "/mavros/local_position/odom", Odometry)
        rospy.wait_for_service(NS + "/reset_episode", timeout=30.0)
        cls.reset = rospy.ServiceProxy(NS + "/reset_episode", ResetEpisode)
        assert cls.episodes.wait_count(1, 30.0), "no episode message"
        cls.initial = cls.episodes.all()[0]

    def reset_and_wait(self, layout_id: int, seed: int):
        res = self.reset(ResetEpisodeRequest(layout_id=layout_id, seed=seed))
        self.assertTrue(res.success, res.message)
        first = self.episodes.wait_for(lambda m: m.episode_id == res.episode_id and m.step == 0, 10.0)
        self.assertIsNotNone(first, "no step 0 of the new episode")
        return res, first

    def test_first_episode_uses_launch_layout(self) -> None:
        self.assertEqual(self.initial.layout_id, 0)

    def test_reset_changes_layout_and_goal(self) -> None:
        before = self.episodes.latest()
        res, first = self.reset_and_wait(2, 7)
        self.assertEqual(res.layout_id, 2)
        self.assertEqual(first.layout_id, 2)
        self.assertNotEqual(res.episode_id, before.episode_id)
        self.assertAlmostEqual(first.goal.x, res.goal.x, places=9)
        self.assertAlmostEqual(first.goal.y, res.goal.y, places=9)
        self.assertAlmostEqual(first.goal.z, res.goal.z, places=9)
        self.assertEqual((first.reward, first.terminated, first.truncated), (0.0, False, False))
        # Layout ids < 0 keep the current layout.
        res2, first2 = self.reset_and_wait(-1, 0)
        self.assertEqual((res2.layout_id, first2.layout_id), (2, 2))

    def test_vehicle_starts_at_returned_pose(self) -> None:
        res, first = self.reset_and_wait(3, 11)
        odom = self.odoms.wait_for(lambda m: m.header.stamp == first.header.stamp, 5.0)
        self.assertIsNotNone(odom, "no odometry with the stamp of step 0")
        p, s = odom.pose.pose.position, res.start.position
        self.assertLess(math.dist((p.x, p.y, p.z), (s.x, s.y, s.z)), 0.03)
        q = res.start.orientation
        self.assertAlmostEqual(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w, 1.0, places=9)

    def test_same_layout_and_seed_give_same_start_and_goal(self) -> None:
        a, _ = self.reset_and_wait(4, 123)
        b, _ = self.reset_and_wait(4, 123)
        self.assertEqual((a.start.position.x, a.start.position.y, a.start.position.z),
                         (b.start.position.x, b.start.position.y, b.start.position.z))
        self.assertEqual((a.goal.x, a.goal.y, a.goal.z), (b.goal.x, b.goal.y, b.goal.z))
        self.assertEqual(b.episode_id, a.episode_id + 1)

    def test_invalid_layout_is_refused_and_node_keeps_running(self) -> None:
        for bad in (12, 99, 50):
            res = self.reset(ResetEpisodeRequest(layout_id=bad, seed=1))
            self.assertFalse(res.success)
            self.assertIn(str(bad), res.message)
        n = self.odoms.count()
        self.assertTrue(self.odoms.wait_count(n + 5, 5.0), "sim stopped publishing after a refused reset")
        res, _ = self.reset_and_wait(1, 5)
        self.assertEqual(res.layout_id, 1)


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_reset_episode", TestResetEpisode)

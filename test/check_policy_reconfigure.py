#!/usr/bin/env python3
"""rostest check (policy_reconfigure.test): dynamic_reconfigure of /uav0/policy. The simulator
replays step 0 of the same layout and seed (same observation; the policy's memory restarts at
each episode), so the setpoint answering it at action_scale 0.5 must be half the one at 1.0,
component by component. A scale of 0 (the server clamps to [0, 1]; the node needs > 0) or NaN
is refused: the previous configuration comes back, a warning is logged, the setpoints stay
halved. enabled false via reconfigure stops the setpoints; ~enable true restarts them and the
reconfigure server reports it."""
import math
import threading
import time
import unittest
from typing import List, Tuple

import rospy
import rostest
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Log
from std_srvs.srv import SetBool
from uav_nav_msgs.msg import EpisodeStep
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest

NS = "/uav0"
LAYOUT = 0
SEEDS = (41, 42, 43)

Vec4 = Tuple[float, float, float, float]


class PolicyReconfigureTest(unittest.TestCase):
    def setUp(self) -> None:
        self.lock = threading.Lock()
        self.episodes: List[EpisodeStep] = []
        self.setpoints: List[TwistStamped] = []
        self.logs: List[Log] = []
        rospy.Subscriber(NS + "/episode", EpisodeStep, self.keep(self.episodes), queue_size=1000)
        rospy.Subscriber(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, self.keep(self.setpoints),
                         queue_size=1000)
        rospy.Subscriber("/rosout", Log, self.keep(self.logs), queue_size=1000)
        rospy.wait_for_service(NS + "/reset_episode", timeout=60.0)
        rospy.wait_for_service(NS + "/policy/enable", timeout=60.0)
        self.reset = rospy.ServiceProxy(NS + "/reset_episode", ResetEpisode)
        self.enable = rospy.ServiceProxy(NS + "/policy/enable", SetBool)
        self.client = Client(NS + "/policy", timeout=60.0)

    def keep(self, into: list):
        def on_msg(msg) -> None:
            with self.lock:
                into.append(msg)
        return on_msg

    def wait_for(self, items: list, pred, timeout_s: float = 15.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                found = [m for m in items if pred(m)]
            if found:
                return found[0]
            time.sleep(0.01)
        return None

    def step0_setpoint(self, seed: int) -> Vec4:
        """The setpoint answering step 0 of a new episode of (LAYOUT, seed)."""
        res = self.reset(ResetEpisodeRequest(layout_id=LAYOUT, seed=seed))
        self.assertTrue(res.success, res.message)
        first = self.wait_for(self.episodes, lambda m: m.episode_id == res.episode_id and m.step == 0)
        self.assertIsNotNone(first, "no step 0")
        sp = self.wait_for(self.setpoints, lambda m: m.header.stamp == first.header.stamp)
        self.assertIsNotNone(sp, "step 0 was not answered")
        t = sp.twist
        return (t.linear.x, t.linear.y, t.linear.z, t.angular.z)

    def refusals_since(self, n: int) -> List[str]:
        with self.lock:
            return [m.msg for m in self.logs[n:] if m.level >= Log.WARN and "reconfigure refused" in m.msg]

    def test_scale_refusal_and_enabled(self) -> None:
        self.assertIsNotNone(self.wait_for(self.setpoints, lambda m: True, 60.0), "no setpoints")
        self.assertEqual(self.client.get_configuration(timeout=10.0)["action_scale"], 1.0)
        full = [self.step0_setpoint(s) for s in SEEDS]
        for sp in full:
            self.assertGreater(math.hypot(sp[0], sp[1]), 0.1, sp)  # something to halve

        self.assertEqual(self.client.update_configuration({"action_scale": 0.5})["action_scale"], 0.5)
        self.assertEqual(rospy.get_param(NS + "/policy/action_scale"), 0.5)
        for seed, f in zip(SEEDS, full):
            half = self.step0_setpoint(seed)
            for k in range(4):
                self.assertAlmostEqual(half[k], 0.5 * f[k], delta=1e-6, msg=(seed, k, half, f))

        with self.lock:
            n_logs = len(self.logs)
        self.assertEqual(self.client.update_configuration({"action_scale": 0.0})["action_scale"], 0.5)
        self.assertEqual(self.client.update_configuration({"action_scale": float("nan")})["action_scale"], 0.5)
        deadline = time.monotonic() + 5.0
        while len(self.refusals_since(n_logs)) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        refused = self.refusals_since(n_logs)
        self.assertEqual(len(refused), 2, refused)
        self.assertIn("action_scale must be in (0, 1], got 0", refused[0])
        self.assertIn("got nan", refused[1])
        again = self.step0_setpoint(SEEDS[0])
        for k in range(4):
            self.assertAlmostEqual(again[k], 0.5 * full[0][k], delta=1e-6)

        # enabled false: no setpoint at all (the simulator holds position after its timeout).
        self.assertFalse(self.client.update_configuration({"enabled": False})["enabled"])
        self.assertFalse(rospy.get_param(NS + "/policy/enabled"))
        time.sleep(0.5)  # answers already on their way
        with self.lock:
            n_sp, n_ep = len(self.setpoints), len(self.episodes)
        time.sleep(2.0)
        with self.lock:
            self.assertEqual(len(self.setpoints), n_sp, "setpoints while disabled")
            self.assertGreater(len(self.episodes), n_ep + 20, "the simulator stopped")

        self.assertTrue(self.enable(True).success)
        deadline = time.monotonic() + 10.0  # the server's parameter_updates reach the client's cache
        while not self.client.get_configuration(timeout=10.0)["enabled"] and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertTrue(self.client.get_configuration(timeout=10.0)["enabled"])
        self.assertTrue(rospy.get_param(NS + "/policy/enabled"))
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            with self.lock:
                if len(self.setpoints) > n_sp:
                    break
            time.sleep(0.05)
        with self.lock:
            self.assertGreater(len(self.setpoints), n_sp, "no setpoints after ~enable")


if __name__ == "__main__":
    rospy.init_node("check_policy_reconfigure")
    rostest.rosrun("dual_memory_policy", "policy_reconfigure", PolicyReconfigureTest)

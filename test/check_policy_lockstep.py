#!/usr/bin/env python3
"""rostest check (policy_lockstep.test): policy_node in the simulator's lockstep loop. Between two
pauses (~enable false halts the loop, since the simulator waits for each answer) it counts the
observations (episode messages) and the setpoints, and compares them with the policy's own
counters on /diagnostics: one policy step per observation, one answer per observation stamped
with it, one memory reset per new episode (plus one per T_max horizon), no gaps, no unsynced
scans, no sensor timeouts; and ~viz draws each answer's commanded velocity as an arrow."""
import threading
import time
import unittest
from typing import Dict, List, Optional

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from std_srvs.srv import SetBool
from uav_nav_msgs.msg import EpisodeStep
from visualization_msgs.msg import Marker

NS = "/uav0"
T_MAX = 600        # the exported model's t_max (PolicyConfig default)
EPISODES = 3       # new episodes to fly between the pauses
COUNTERS = ("steps", "memory_resets", "memory_gaps", "unsynced_scans", "duplicate_scans",
            "sensor_timeouts", "nonfinite_outputs")


class PolicyLockstepTest(unittest.TestCase):
    def setUp(self) -> None:
        self.lock = threading.Lock()
        self.episodes: List[EpisodeStep] = []
        self.setpoints: List[TwistStamped] = []
        self.arrows: List[Marker] = []
        self.diag: Optional[Dict[str, str]] = None
        self.diag_count = 0
        rospy.Subscriber(NS + "/episode", EpisodeStep, self.on_episode, queue_size=10000, tcp_nodelay=True)
        rospy.Subscriber(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, self.on_setpoint,
                         queue_size=10000, tcp_nodelay=True)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=10)
        rospy.Subscriber(NS + "/policy/viz", Marker, self.on_arrow, queue_size=10000, tcp_nodelay=True)
        rospy.wait_for_service(NS + "/policy/enable", timeout=60.0)
        self.enable = rospy.ServiceProxy(NS + "/policy/enable", SetBool)

    def on_episode(self, msg: EpisodeStep) -> None:
        with self.lock:
            self.episodes.append(msg)

    def on_setpoint(self, msg: TwistStamped) -> None:
        with self.lock:
            self.setpoints.append(msg)

    def on_arrow(self, msg: Marker) -> None:
        with self.lock:
            self.arrows.append(msg)

    def on_diag(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == NS + "/policy: policy":
                with self.lock:
                    self.diag = {kv.key: kv.value for kv in status.values}
                    self.diag_count += 1

    def wait(self, pred, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s  # wall time: sim time only moves with the loop
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if pred():
                return True
            time.sleep(0.05)
        return False

    def pause(self) -> Dict[str, int]:
        """Disables the policy, waits until the loop has stopped, returns the policy's counters."""
        self.assertTrue(self.enable(False).success)

        def settled() -> bool:
            with self.lock:
                n = len(self.episodes)
            time.sleep(1.0)
            with self.lock:
                return len(self.episodes) == n
        self.assertTrue(self.wait(settled, 20.0), "the lockstep loop did not stop when disabled")
        # Two diagnostics reports after the stop, so the counters include the last step.
        with self.lock:
            seen = self.diag_count
        self.assertTrue(self.wait(lambda: self.diag_count >= seen + 2, 10.0), "no /diagnostics")
        with self.lock:
            return {k: int(float(self.diag[k])) for k in COUNTERS}

    def test_each_observation_stepped_and_answered_once_and_memory_reset_per_episode(self) -> None:
        self.assertTrue(self.wait(lambda: len(self.episodes) > 50, 60.0), "lockstep loop not running")
        before = self.pause()
        with self.lock:
            self.episodes.clear()
            self.setpoints.clear()
            self.arrows.clear()
        self.assertTrue(self.enable(True).success)

        def new_episodes() -> int:
            with self.lock:
                return sum(1 for m in self.episodes if m.step == 0)
        self.assertTrue(self.wait(lambda: new_episodes() >= EPISODES, 120.0),
                        f"fewer than {EPISODES} new episodes within 120 s")
        after = self.pause()
        with self.lock:
            episodes = list(self.episodes)
            setpoints = list(self.setpoints)
            arrows = list(self.arrows)
        delta = {k: after[k] - before[k] for k in COUNTERS}
        rospy.loginfo("lockstep window: %d observations, %d setpoints, counters %s",
                      len(episodes), len(setpoints), delta)

        self.assertEqual(delta["steps"], len(episodes), "policy steps != observations")
        starts = sum(1 for m in episodes if m.step == 0)
        horizons = sum(1 for m in episodes if m.step > 0 and m.step % T_MAX == 0)
        self.assertEqual(delta["memory_resets"], starts + horizons,
                         f"{starts} episode starts and {horizons} T_max horizons")
        for k in ("memory_gaps", "unsynced_scans", "duplicate_scans", "sensor_timeouts",
                  "nonfinite_outputs"):
            self.assertEqual(delta[k], 0, k)

        # The first setpoint answers the observation pending at the first pause (sent on
        # ~enable); each later one answers one observation of the window, with its stamp.
        obs_stamps = [m.header.stamp for m in episodes]
        answered = [m.header.stamp for m in setpoints[1:]]
        self.assertEqual(len(answered), len(set(answered)), "an observation was answered twice")
        self.assertTrue(set(answered) <= set(obs_stamps), "a setpoint answers no observation")
        # All but the last observation (in flight at the second pause) are answered.
        self.assertGreaterEqual(len(answered), len(obs_stamps) - 1)

        # ~viz: an arrow per answer from the vehicle along the commanded velocity.
        by_stamp = {m.header.stamp: m for m in setpoints}
        drawn = [(a, by_stamp[a.header.stamp]) for a in arrows if a.header.stamp in by_stamp]
        self.assertGreaterEqual(len(drawn), len(setpoints) // 2, "few ~viz arrows for the setpoints")
        for arrow, sp in drawn:
            self.assertEqual((arrow.type, arrow.header.frame_id), (Marker.ARROW, sp.header.frame_id))
            v = sp.twist.linear
            self.assertEqual([(p.x, p.y, p.z) for p in arrow.points], [(0.0, 0.0, 0.0), (v.x, v.y, v.z)])


if __name__ == "__main__":
    rospy.init_node("check_policy_lockstep")
    rostest.rosrun("dual_memory_policy", "check_policy_lockstep", PolicyLockstepTest)

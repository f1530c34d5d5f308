#!/usr/bin/env python3
"""rostest check (policy_reload.test): ~reload_weights refuses a corrupt, a truncated and a
missing file with a reply that says why, while setpoints keep coming from the old weights
(version and sha256 on /diagnostics unchanged); then a valid file of another version is accepted,
its version is in the reply, and /diagnostics reports it once the node flies it."""
import os
import subprocess
import tempfile
import threading
import time
import unittest
from typing import Dict, List, Optional

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from uav_nav_msgs.srv import ReloadWeights

NS = "/uav0"
NEW_VERSION = 7


class PolicyReloadTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        cls.lock = threading.Lock()
        cls.setpoint_times: List[float] = []
        cls.diag: Optional[Dict[str, str]] = None
        rospy.Subscriber(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, cls.on_setpoint,
                         queue_size=200, tcp_nodelay=True)
        rospy.Subscriber("/diagnostics", DiagnosticArray, cls.on_diagnostics, queue_size=10)
        cls.weights = rospy.get_param(NS + "/policy/weights")
        rospy.wait_for_service(NS + "/policy/reload_weights", timeout=60.0)
        cls.reload = rospy.ServiceProxy(NS + "/policy/reload_weights", ReloadWeights)
        cls.tmp = tempfile.mkdtemp(prefix="check_policy_reload_")

    @classmethod
    def on_setpoint(cls, msg: TwistStamped) -> None:
        with cls.lock:
            cls.setpoint_times.append(time.monotonic())

    @classmethod
    def on_diagnostics(cls, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == NS + "/policy: policy":
                with cls.lock:
                    cls.diag = {kv.key: kv.value for kv in status.values}

    def count_between(self, t0: float, t1: float) -> int:
        with self.lock:
            return sum(1 for t in self.setpoint_times if t0 <= t <= t1)

    def wait_diag(self, pred, timeout_s: float) -> Optional[Dict[str, str]]:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                d = self.diag
            if d is not None and pred(d):
                return d
            time.sleep(0.05)
        return None

    def wait_flying(self) -> Dict[str, str]:
        deadline = time.monotonic() + 40.0
        while time.monotonic() < deadline and self.count_between(time.monotonic() - 1.0, 1e18) < 15:
            time.sleep(0.1)
        self.assertGreaterEqual(self.count_between(time.monotonic() - 1.0, 1e18), 15,
                                "policy is not publishing setpoints at about 20 Hz")
        d = self.wait_diag(lambda d: int(d["steps"]) > 0, 10.0)
        self.assertIsNotNone(d, "no /diagnostics from the policy node")
        return d

    def write_corrupt(self, name: str, mutate) -> str:
        with open(self.weights, "rb") as f:
            data = bytearray(f.read())
        path = os.path.join(self.tmp, name)
        with open(path, "wb") as f:
            f.write(mutate(data))
        return path

    def assert_refused_and_still_flying(self, path: str, reason: str) -> None:
        before = self.wait_flying()
        t0 = time.monotonic()
        res = self.reload(path)
        t1 = time.monotonic()
        self.assertFalse(res.success, f"{path} was accepted: {res.message}")
        self.assertIn(path, res.message)
        self.assertIn(reason, res.message.lower())
        self.assertIn("still flying version 0", res.message)
        self.assertEqual(res.version, 0)
        time.sleep(1.5)
        n = self.count_between(t0, t1 + 1.5)
        self.assertGreaterEqual(n, 0.75 * 20.0 * (t1 + 1.5 - t0), f"{n} setpoints during and after the refused reload")
        after = self.wait_diag(lambda d: int(d["steps"]) > int(before["steps"]) + 10, 10.0)
        self.assertIsNotNone(after, "the policy stopped stepping")
        self.assertEqual(after["policy_version"], "0")
        self.assertEqual(after["weights_sha256"], before["weights_sha256"])
        self.assertEqual(after["swaps"], "0")

    def test_1_flipped_bit_is_refused_and_old_weights_keep_flying(self) -> None:
        def flip(data: bytearray) -> bytes:
            data[len(data) // 2] ^= 0x10
            return bytes(data)
        self.assert_refused_and_still_flying(self.write_corrupt("flipped.uavw", flip), "sha")

    def test_2_truncated_file_is_refused(self) -> None:
        self.assert_refused_and_still_flying(
            self.write_corrupt("truncated.uavw", lambda d: bytes(d[: len(d) // 3])), "truncat")

    def test_3_missing_file_is_refused(self) -> None:
        self.assert_refused_and_still_flying(os.path.join(self.tmp, "missing.uavw"), "no such file")

    def test_4_valid_file_is_accepted_and_its_version_flown(self) -> None:
        out = subprocess.run(["rosrun", "dual_memory_policy", "export_test_weights.py", "--seed", "1",
                              "--policy-version", str(NEW_VERSION)],
                             check=True, stdout=subprocess.PIPE, text=True)
        path = out.stdout.strip()
        self.wait_flying()
        t0 = time.monotonic()
        res = self.reload(path)
        rospy.loginfo("valid reload answered in %.3f s: %s", time.monotonic() - t0, res.message)
        self.assertTrue(res.success, res.message)
        self.assertEqual(res.version, NEW_VERSION)
        self.assertIn(f"version {NEW_VERSION}", res.message)
        d = self.wait_diag(lambda d: d["policy_version"] == str(NEW_VERSION), 10.0)
        self.assertIsNotNone(d, "diagnostics never reported the new version")
        self.assertEqual(d["weights"], path)
        self.assertEqual(d["swaps"], "1")
        time.sleep(1.0)
        t1 = time.monotonic()
        n = self.count_between(t0, t1)
        self.assertGreaterEqual(n, 0.75 * 20.0 * (t1 - t0), f"{n} setpoints around the swap")


if __name__ == "__main__":
    rospy.init_node("check_policy_reload")
    rostest.rosrun("dual_memory_policy", "check_policy_reload", PolicyReloadTest)

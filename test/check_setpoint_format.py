#!/usr/bin/env python3
"""rostest check (policy_rate.test): policy_node's setpoints against the real-time simulator answer
the scans one by one, stamped with the scan's stamp, in <ns>/base_stabilized, within the action
limits (DESIGN 4.1, 4.3), and come from the network (not all zero)."""
import threading
import time
import unittest
from typing import List

import rospy
import rostest
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import LaserScan

LIMITS = (3.0, 1.0, 1.0, 1.0)  # vx, vy, vz [m/s], wz [rad/s]: the exporter's defaults
COLLECT_S = 4.0


class SetpointFormatTest(unittest.TestCase):
    def setUp(self) -> None:
        self.lock = threading.Lock()
        self.scan_stamps: List[rospy.Time] = []
        self.setpoints: List[TwistStamped] = []
        self.collecting = False
        rospy.Subscriber("/uav0/scan", LaserScan, self.on_scan, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber("/uav0/mavros/setpoint_velocity/cmd_vel", TwistStamped, self.on_setpoint,
                         queue_size=100, tcp_nodelay=True)

    def on_scan(self, msg: LaserScan) -> None:
        with self.lock:
            if self.collecting:
                self.scan_stamps.append(msg.header.stamp)

    def on_setpoint(self, msg: TwistStamped) -> None:
        with self.lock:
            if self.collecting:
                self.setpoints.append(msg)

    def wait_for_answers(self, timeout_s: float) -> bool:
        """Waits until setpoints answer scans (the sim and the policy are both up)."""
        deadline = time.monotonic() + timeout_s
        with self.lock:
            self.collecting = True
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                scans = {s for s in self.scan_stamps}
                if sum(1 for m in self.setpoints if m.header.stamp in scans) >= 5:
                    self.scan_stamps.clear()
                    self.setpoints.clear()
                    return True
            time.sleep(0.05)
        return False

    def test_setpoints_answer_scans_with_their_stamp_frame_and_limits(self) -> None:
        self.assertTrue(self.wait_for_answers(40.0), "no setpoint answered a scan within 40 s")
        time.sleep(COLLECT_S)
        with self.lock:
            scans = list(self.scan_stamps)
            setpoints = list(self.setpoints)
        self.assertGreater(len(scans), 0.8 * 20 * COLLECT_S, f"only {len(scans)} scans in {COLLECT_S} s")
        scan_set = set(scans)
        answered = [m for m in setpoints if m.header.stamp in scan_set]
        # Every scan but the last one or two (in flight) is answered exactly once.
        self.assertGreaterEqual(len(answered), len(scans) - 2,
                                f"{len(answered)} of {len(scans)} scans answered")
        stamps = [m.header.stamp for m in answered]
        self.assertEqual(len(stamps), len(set(stamps)), "a scan was answered twice")
        self.assertEqual(len(setpoints), len(answered),
                         f"{len(setpoints) - len(answered)} setpoints answer no scan")
        for m in setpoints:
            self.assertEqual(m.header.frame_id, "uav0/base_stabilized")
            t = m.twist
            for value, limit in zip((t.linear.x, t.linear.y, t.linear.z, t.angular.z), LIMITS):
                self.assertLessEqual(abs(value), limit + 1e-6)
            self.assertEqual(t.angular.x, 0.0)
            self.assertEqual(t.angular.y, 0.0)
        moving = [m for m in setpoints if abs(m.twist.linear.x) + abs(m.twist.linear.y) > 1e-4]
        self.assertGreater(len(moving), 0.9 * len(setpoints), "setpoints are (nearly) all zero")


if __name__ == "__main__":
    rospy.init_node("check_setpoint_format")
    rostest.rosrun("dual_memory_policy", "check_setpoint_format", SetpointFormatTest)

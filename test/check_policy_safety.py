#!/usr/bin/env python3
"""rostest check (policy_safety.test): policy_node's safety behaviour against sensors this node
publishes itself (20 Hz scan and odometry, static map -> uav0/odom): nothing is published before
~enable; every good scan is answered with its stamp; scans with out-of-order or NaN angles are
dropped; scan or odometry silence gives zero-velocity setpoints within 0.5 s, at about 20 Hz; the
policy resumes when the sensors come back (DESIGN 4.1, 6)."""
import math
import threading
import time
import unittest
from typing import List, Optional

import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import TransformStamped, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_srvs.srv import SetBool

NS = "/uav0"
RATE_HZ = 20.0
ZERO_DEADLINE_S = 0.5  # DESIGN/issue: zero setpoints within 0.5 s of silence


def is_zero(m: TwistStamped) -> bool:
    t = m.twist
    return t.linear.x == 0.0 and t.linear.y == 0.0 and t.linear.z == 0.0 and t.angular.z == 0.0


class Sensors(threading.Thread):
    """Publishes scan and odometry at 20 Hz; what it sends is switched by the test."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.lock = threading.Lock()
        self.scan_mode = "good"  # good | bad | off
        self.odom_on = True
        self.sent_good: List[rospy.Time] = []
        self.sent_bad: List[rospy.Time] = []
        self.last_good_wall: Optional[float] = None
        self.last_odom_wall: Optional[float] = None
        self.scan_pub = rospy.Publisher(NS + "/scan", LaserScan, queue_size=10, tcp_nodelay=True)
        self.odom_pub = rospy.Publisher(NS + "/mavros/local_position/odom", Odometry, queue_size=10,
                                        tcp_nodelay=True)
        self.scan = LaserScan()
        self.scan.header.frame_id = "uav0/laser"
        self.scan.angle_min = -math.pi
        self.scan.angle_increment = 2.0 * math.pi / 360.0
        self.scan.angle_max = math.pi - self.scan.angle_increment
        self.scan.range_min = 0.06
        self.scan.range_max = 5.0
        # A corridor 4 m wide seen from its centre line: walls at |y| = 2 m, open ahead.
        self.scan.ranges = [min(5.0, 2.0 / max(abs(math.sin(-math.pi + i * self.scan.angle_increment)), 1e-3))
                            for i in range(360)]
        self.odom = Odometry()
        self.odom.header.frame_id = "uav0/odom"
        self.odom.child_frame_id = "uav0/base_link"
        self.odom.pose.pose.position.x = 1.5
        self.odom.pose.pose.position.z = 1.5
        self.odom.pose.pose.orientation.w = 1.0

    def set(self, scan_mode: Optional[str] = None, odom_on: Optional[bool] = None) -> None:
        with self.lock:
            if scan_mode is not None:
                self.scan_mode = scan_mode
            if odom_on is not None:
                self.odom_on = odom_on

    def run(self) -> None:
        period = 1.0 / RATE_HZ
        next_t = time.monotonic()
        bad_kind = 0
        while not rospy.is_shutdown():
            with self.lock:
                scan_mode, odom_on = self.scan_mode, self.odom_on
            stamp = rospy.Time.now()
            if odom_on:
                self.odom.header.stamp = stamp
                self.odom_pub.publish(self.odom)
                with self.lock:
                    self.last_odom_wall = time.monotonic()
            if scan_mode != "off":
                self.scan.header.stamp = stamp
                if scan_mode == "bad":
                    # alternately out of order and NaN
                    bad_kind ^= 1
                    self.scan.angle_min = math.pi if bad_kind else float("nan")
                    self.scan.angle_increment = -2.0 * math.pi / 360.0 if bad_kind else 2.0 * math.pi / 360.0
                else:
                    self.scan.angle_min = -math.pi
                    self.scan.angle_increment = 2.0 * math.pi / 360.0
                self.scan_pub.publish(self.scan)
                with self.lock:
                    (self.sent_good if scan_mode == "good" else self.sent_bad).append(stamp)
                    if scan_mode == "good":
                        self.last_good_wall = time.monotonic()
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))


class PolicySafetyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        cls.lock = threading.Lock()
        cls.received: List[tuple] = []  # (wall time of receipt, msg)
        rospy.Subscriber(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, cls.on_setpoint,
                         queue_size=200, tcp_nodelay=True)
        cls.tf = tf2_ros.StaticTransformBroadcaster()
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id = "map"
        t.child_frame_id = "uav0/odom"
        t.transform.rotation.w = 1.0
        cls.tf.sendTransform(t)
        cls.sensors = Sensors()
        cls.sensors.start()
        rospy.wait_for_service(NS + "/policy/enable", timeout=60.0)
        cls.enable = rospy.ServiceProxy(NS + "/policy/enable", SetBool)

    @classmethod
    def on_setpoint(cls, msg: TwistStamped) -> None:
        with cls.lock:
            cls.received.append((time.monotonic(), msg))

    def since(self, t0: float) -> List[tuple]:
        with self.lock:
            return [(t, m) for t, m in self.received if t >= t0]

    def wait_until(self, pred, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if pred():
                return True
            time.sleep(0.01)
        return False

    def test_1_publishes_nothing_until_enabled(self) -> None:
        # The policy node is up (its service exists) and the sensors have run for 2 s.
        t0 = time.monotonic()
        time.sleep(2.0)
        self.assertEqual(len(self.since(0.0)), 0, "setpoints published while disabled")
        res = self.enable(True)
        self.assertTrue(res.success)
        self.assertTrue(self.wait_until(lambda: len(self.since(t0)) >= 10, 10.0),
                        "fewer than 10 setpoints within 10 s of ~enable")

    def test_2_answers_each_good_scan_with_its_stamp(self) -> None:
        with self.sensors.lock:
            n0 = len(self.sensors.sent_good)
        t0 = time.monotonic()
        time.sleep(2.0)
        with self.sensors.lock:
            sent = set(self.sensors.sent_good[n0:])
        got = [m for _, m in self.since(t0)]
        answered = [m for m in got if m.header.stamp in sent]
        self.assertGreaterEqual(len(answered), len(sent) - 3, f"{len(answered)} of {len(sent)} scans answered")
        self.assertTrue(all(m.header.frame_id == "uav0/base_stabilized" for m in got))
        self.assertGreater(sum(1 for m in answered if not is_zero(m)), 0.9 * len(answered),
                           "the policy's answers are zero")

    def test_3_scans_with_bad_angles_are_dropped_and_count_as_silence(self) -> None:
        self.sensors.set(scan_mode="bad")
        t0 = time.monotonic()
        time.sleep(1.5)
        self.sensors.set(scan_mode="good")
        with self.sensors.lock:
            bad = set(self.sensors.sent_bad)
        got = [m for _, m in self.since(t0)]
        self.assertGreater(len(bad), 10)
        self.assertEqual([m for m in got if m.header.stamp in bad], [], "a bad scan was answered")
        zeros = [m for m in got if is_zero(m)]
        self.assertGreater(len(zeros), 10, "bad scans only: expected zero setpoints from the watchdog")
        self.assertTrue(self.wait_until(lambda: any(not is_zero(m) for _, m in self.since(time.monotonic() - 0.2)), 5.0),
                        "no policy setpoint after good scans resumed")

    def test_4_scan_silence_gives_zero_setpoints_within_half_a_second(self) -> None:
        self.sensors.set(scan_mode="off")
        time.sleep(0.1)
        with self.sensors.lock:
            last_scan = self.sensors.last_good_wall
        time.sleep(1.5)
        after = self.since(last_scan)
        first_zero = next((t for t, m in after if is_zero(m)), None)
        self.assertIsNotNone(first_zero, "no zero setpoint after the scans stopped")
        rospy.loginfo("first zero setpoint %.3f s after the last scan", first_zero - last_scan)
        self.assertLessEqual(first_zero - last_scan, ZERO_DEADLINE_S,
                             f"first zero setpoint {first_zero - last_scan:.3f} s after the last scan")
        # From the deadline on, only zeros. Before it, an answer to a scan that was queued while the
        # node was descheduled may still follow the first zero (seen once on a loaded machine).
        tail = [(t, m) for t, m in after if t >= last_scan + ZERO_DEADLINE_S]
        self.assertTrue(all(is_zero(m) for _, m in tail), "a non-zero setpoint during scan silence")
        span = tail[-1][0] - tail[0][0]
        rate = (len(tail) - 1) / span if span > 0 else 0.0
        self.assertGreater(rate, 15.0, f"zero setpoints at {rate:.1f} Hz, expected about 20")

    def test_5_policy_resumes_when_scans_return(self) -> None:
        t0 = time.monotonic()
        self.sensors.set(scan_mode="good")
        self.assertTrue(self.wait_until(lambda: sum(1 for _, m in self.since(t0) if not is_zero(m)) >= 5, 5.0),
                        "fewer than 5 policy setpoints within 5 s of the scans' return")

    def test_6_odometry_silence_gives_zero_setpoints_within_half_a_second(self) -> None:
        self.sensors.set(odom_on=False)
        time.sleep(0.1)
        with self.sensors.lock:
            last_odom = self.sensors.last_odom_wall
        time.sleep(1.5)
        self.sensors.set(odom_on=True)
        after = self.since(last_odom)
        first_zero = next((t for t, m in after if is_zero(m)), None)
        self.assertIsNotNone(first_zero, "no zero setpoint after odometry stopped")
        rospy.loginfo("first zero setpoint %.3f s after the last odometry", first_zero - last_odom)
        self.assertLessEqual(first_zero - last_odom, ZERO_DEADLINE_S)
        self.assertTrue(all(is_zero(m) for t, m in after if last_odom + ZERO_DEADLINE_S <= t <= last_odom + 1.5),
                        "a non-zero setpoint during odometry silence")

    def test_7_disable_stops_publishing(self) -> None:
        self.assertTrue(self.enable(False).success)
        time.sleep(0.3)  # setpoints already in flight
        t0 = time.monotonic()
        time.sleep(1.0)
        self.assertEqual(len(self.since(t0)), 0, "setpoints published after ~enable false")


if __name__ == "__main__":
    rospy.init_node("check_policy_safety")
    rostest.rosrun("dual_memory_policy", "check_policy_safety", PolicySafetyTest)

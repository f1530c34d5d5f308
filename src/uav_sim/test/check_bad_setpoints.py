#!/usr/bin/env python3
"""rostest: NaN, Inf and absurd setpoints (stamped and unstamped) are rejected with a WARN from
the sim node, odometry stays finite and the vehicle still obeys a valid setpoint afterwards."""
import math
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log

from check_util import Collector, wait_connected

NS = "/uav0"
SIM_NODE = NS + "/uav_sim"


def twist(vx: float, vy: float = 0.0, vz: float = 0.0, wz: float = 0.0) -> Twist:
    t = Twist()
    t.linear.x, t.linear.y, t.linear.z, t.angular.z = vx, vy, vz, wz
    return t


class TestBadSetpoints(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_bad_setpoints")
        cls.logs = Collector("/rosout", Log, tcp_nodelay=False)
        cls.odoms = Collector(NS + "/mavros/local_position/odom", Odometry)
        cls.stamped = rospy.Publisher(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, queue_size=10)
        cls.unstamped = rospy.Publisher(NS + "/mavros/setpoint_velocity/cmd_vel_unstamped", Twist, queue_size=10)
        assert wait_connected(cls.stamped) and wait_connected(cls.unstamped), "sim does not subscribe setpoints"
        assert cls.odoms.wait_count(1, 30.0), "no odometry"

    def send_for(self, t: Twist, duration_s: float, stamped: bool = True) -> None:
        end = time.monotonic() + duration_s
        while time.monotonic() < end:
            if stamped:
                msg = TwistStamped(twist=t)
                msg.header.stamp = rospy.Time.now()
                self.stamped.publish(msg)
            else:
                self.unstamped.publish(t)
            time.sleep(0.05)

    def assert_odometry_finite_since(self, start: int) -> Odometry:
        self.assertTrue(self.odoms.wait_count(start + 10, 5.0), "odometry stopped")
        for o in self.odoms.all()[start:]:
            p, v = o.pose.pose.position, o.twist.twist.linear
            q = o.pose.pose.orientation
            for x in (p.x, p.y, p.z, v.x, v.y, v.z, q.x, q.y, q.z, q.w):
                self.assertTrue(math.isfinite(x))
        return self.odoms.latest()

    def test_garbage_setpoints_are_rejected_and_vehicle_still_flies(self) -> None:
        start = self.odoms.count()
        p0 = self.odoms.latest().pose.pose.position
        garbage = [twist(math.nan), twist(0.0, math.inf), twist(0.0, 0.0, -math.inf),
                   twist(0.0, 0.0, 0.0, math.nan), twist(1e6), twist(0.0, -1e9)]
        for g in garbage:
            self.send_for(g, 0.3)
            self.send_for(g, 0.2, stamped=False)
        last = self.assert_odometry_finite_since(start)
        p = last.pose.pose.position
        # Nothing was integrated: the vehicle hovered near where it was.
        self.assertLess(math.dist((p.x, p.y, p.z), (p0.x, p0.y, p0.z)), 0.5)

        warn = self.logs.wait_for(lambda m: m.name == SIM_NODE and m.level == Log.WARN
                                  and "rejected setpoint" in m.msg, 5.0)
        self.assertIsNotNone(warn, "no WARN about rejected setpoints from " + SIM_NODE)

        # A valid setpoint afterwards is obeyed: forward at 1 m/s in base_stabilized.
        n = self.odoms.count()
        self.send_for(twist(1.0), 2.0)
        after = self.assert_odometry_finite_since(n)
        self.assertGreater(after.twist.twist.linear.x, 0.5)
        self.assertGreater(after.pose.pose.position.x, p.x + 0.5)

    def test_silence_holds_position_with_warning(self) -> None:
        self.send_for(twist(0.0), 2.5)  # ends any hold and lets the warning throttle (2 s) expire
        logs_start = self.logs.count()
        time.sleep(1.5)  # > setpoint_timeout_s (0.5 s) without setpoints
        warn = self.logs.wait_for(lambda m: m.name == SIM_NODE and m.level == Log.WARN
                                  and "holding position" in m.msg, 5.0, start=logs_start)
        self.assertIsNotNone(warn, "no WARN about the setpoint timeout from " + SIM_NODE)
        start = self.odoms.count()
        last = self.assert_odometry_finite_since(start)
        v = last.twist.twist.linear
        self.assertLess(math.sqrt(v.x ** 2 + v.y ** 2 + v.z ** 2), 0.5)


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_bad_setpoints", TestBadSetpoints)

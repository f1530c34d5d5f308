#!/usr/bin/env python3
"""rostest check (vehicle.test): launch/vehicle.launch's policy_node flying the simulator as if it
were a real vehicle. The scan is 720 beams over 270 deg and no episode topic exists; the test
starts the episode with reset_episode (for its goal only), publishes that goal on the goal topic
in frame `site` (map -> site is a static tf of the launch file), checks that every setpoint is
zero while the node is disabled (before and after the goal arrives), enables it and follows the
odometry until the vehicle is within the 0.3 m goal radius; disabled again, zeros again."""
import math
import threading
import time
import unittest
from typing import List, Optional

import rospy
import rostest
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from std_srvs.srv import SetBool, Trigger
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest

NS = "/uav0"
SITE_IN_MAP = (20.0, 0.5, 0.0)  # vehicle.test's static map -> site
GOAL_RADIUS_M = 0.3
FLIGHT_TIMEOUT_S = 60.0         # wall; the episode itself ends after 30 s of sim time


class VehicleTest(unittest.TestCase):
    def setUp(self) -> None:
        self.lock = threading.Lock()
        self.setpoints: List[TwistStamped] = []
        self.odom: Optional[Odometry] = None
        self.scan: Optional[LaserScan] = None
        rospy.Subscriber(NS + "/mavros/setpoint_velocity/cmd_vel", TwistStamped, self.on_setpoint,
                         queue_size=1000)
        rospy.Subscriber(NS + "/mavros/local_position/odom", Odometry, self.on_odom, queue_size=10)
        rospy.Subscriber(NS + "/scan", LaserScan, self.on_scan, queue_size=10)
        self.goal_pub = rospy.Publisher(NS + "/goal", PoseStamped, queue_size=1, latch=True)
        for srv in (NS + "/reset_episode", "/policy/enable", "/policy/reset_memory"):
            rospy.wait_for_service(srv, timeout=60.0)
        self.reset = rospy.ServiceProxy(NS + "/reset_episode", ResetEpisode)
        self.enable = rospy.ServiceProxy("/policy/enable", SetBool)
        self.reset_memory = rospy.ServiceProxy("/policy/reset_memory", Trigger)

    def on_setpoint(self, msg: TwistStamped) -> None:
        with self.lock:
            self.setpoints.append(msg)

    def on_odom(self, msg: Odometry) -> None:
        with self.lock:
            self.odom = msg

    def on_scan(self, msg: LaserScan) -> None:
        with self.lock:
            self.scan = msg

    def setpoints_during(self, seconds: float) -> List[TwistStamped]:
        with self.lock:
            n = len(self.setpoints)
        time.sleep(seconds)
        with self.lock:
            return self.setpoints[n:]

    def assert_all_zero(self, sps: List[TwistStamped], what: str) -> None:
        self.assertGreater(len(sps), 20, f"{what}: {len(sps)} setpoints in 2 s (PX4 needs > 2 Hz)")
        for sp in sps:
            t = sp.twist
            self.assertEqual((t.linear.x, t.linear.y, t.linear.z, t.angular.z), (0.0, 0.0, 0.0, 0.0), what)

    def test_disabled_zero_then_flies_to_the_goal(self) -> None:
        layout = int(rospy.get_param("~layout"))
        seed = int(rospy.get_param("~seed"))
        deadline = time.monotonic() + 30.0
        while self.scan is None and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertIsNotNone(self.scan, "no scan")
        self.assertEqual(len(self.scan.ranges), 720)
        self.assertAlmostEqual(self.scan.angle_min, -math.radians(135.0), places=5)
        self.assertAlmostEqual(self.scan.angle_max, math.radians(135.0), places=5)
        published = [name for name, _ in rospy.get_published_topics()]
        self.assertNotIn(NS + "/episode", published)

        res = self.reset(ResetEpisodeRequest(layout_id=layout, seed=seed))
        self.assertTrue(res.success, res.message)
        goal_map = (res.goal.x, res.goal.y, res.goal.z)
        self.assert_all_zero(self.setpoints_during(2.0), "disabled, no goal")

        goal = PoseStamped()
        goal.header.frame_id = "site"
        goal.header.stamp = rospy.Time.now()
        goal.pose.position.x, goal.pose.position.y, goal.pose.position.z = (
            g - s for g, s in zip(goal_map, SITE_IN_MAP))
        goal.pose.orientation.w = 1.0
        self.goal_pub.publish(goal)
        self.assert_all_zero(self.setpoints_during(2.0), "disabled, with a goal")
        self.assertTrue(self.reset_memory().success)

        self.assertTrue(self.enable(True).success)
        closest = math.inf
        deadline = time.monotonic() + FLIGHT_TIMEOUT_S
        while time.monotonic() < deadline and closest > GOAL_RADIUS_M:
            with self.lock:
                odom = self.odom
            p = odom.pose.pose.position
            closest = min(closest, math.dist((p.x, p.y, p.z), goal_map))
            time.sleep(0.02)
        with self.lock:
            flown = [sp for sp in self.setpoints if sp.twist.linear.x != 0.0]
        rospy.loginfo("vehicle: closest approach %.3f m to the goal (%.2f, %.2f, %.2f), %d non-zero setpoints",
                      closest, *goal_map, len(flown))
        self.assertLessEqual(closest, GOAL_RADIUS_M, "the vehicle did not reach the goal")

        self.assertTrue(self.enable(False).success)
        time.sleep(0.3)
        self.assert_all_zero(self.setpoints_during(2.0), "disabled again")


if __name__ == "__main__":
    rospy.init_node("check_vehicle")
    rostest.rosrun("dual_memory_policy", "vehicle", VehicleTest)

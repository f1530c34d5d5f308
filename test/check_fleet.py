#!/usr/bin/env python3
"""rostest check (fleet.test): launch/fleet.launch's vehicles keep apart. Every vehicle's scan,
odometry and setpoints carry its own frames (uav<k>/laser, uav<k>/odom -> uav<k>/base_link,
uav<k>/base_stabilized), tf's map -> uav<k>/base_link is that vehicle's own odometry, and at one
stamp the vehicles stand at different places (each flies its own corridor and seeds)."""
import itertools
import math
import unittest
from typing import List, Tuple

import rospy
import rostest
import tf2_ros
import yaml
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

TIMEOUT_S = 30.0


class FleetFramesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_fleet")
        cls.names = [f"uav{k}" for k in range(int(rospy.get_param("~vehicles")))]
        cls.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        cls.listener = tf2_ros.TransformListener(cls.buffer)

    def test_each_vehicle_carries_its_own_frames(self) -> None:
        for ns in self.names:
            scan = rospy.wait_for_message(f"/{ns}/scan", LaserScan, timeout=TIMEOUT_S)
            odom = rospy.wait_for_message(f"/{ns}/mavros/local_position/odom", Odometry, timeout=TIMEOUT_S)
            setpoint = rospy.wait_for_message(f"/{ns}/mavros/setpoint_velocity/cmd_vel", TwistStamped,
                                              timeout=TIMEOUT_S)
            self.assertEqual(scan.header.frame_id, f"{ns}/laser")
            self.assertEqual((odom.header.frame_id, odom.child_frame_id), (f"{ns}/odom", f"{ns}/base_link"))
            self.assertEqual(setpoint.header.frame_id, f"{ns}/base_stabilized")
        self.assertTrue(self.buffer.can_transform("map", f"{self.names[-1]}/laser", rospy.Time(0),
                                                  rospy.Duration(TIMEOUT_S)))
        frames = yaml.safe_load(self.buffer.all_frames_as_yaml())
        for ns in self.names:
            self.assertEqual(frames[f"{ns}/odom"]["parent"], "map")
            self.assertEqual(frames[f"{ns}/base_link"]["parent"], f"{ns}/odom")
            self.assertEqual(frames[f"{ns}/laser"]["parent"], f"{ns}/base_link")

    def test_tf_of_each_vehicle_is_its_own_odometry(self) -> None:
        for ns in self.names:
            odom = rospy.wait_for_message(f"/{ns}/mavros/local_position/odom", Odometry, timeout=TIMEOUT_S)
            t = self.buffer.lookup_transform("map", f"{ns}/base_link", odom.header.stamp,
                                             rospy.Duration(TIMEOUT_S)).transform.translation
            p = odom.pose.pose.position
            for got, want in ((t.x, p.x), (t.y, p.y), (t.z, p.z)):
                self.assertAlmostEqual(got, want, places=6, msg=ns)

    def test_vehicles_stand_apart_at_one_stamp(self) -> None:
        # The realtime sim stamps every vehicle's tick alike, so one stamp holds all poses.
        stamp = rospy.wait_for_message(f"/{self.names[0]}/mavros/local_position/odom", Odometry,
                                       timeout=TIMEOUT_S).header.stamp
        poses: List[Tuple[float, float, float]] = []
        for ns in self.names:
            t = self.buffer.lookup_transform("map", f"{ns}/base_link", stamp,
                                             rospy.Duration(TIMEOUT_S)).transform.translation
            poses.append((t.x, t.y, t.z))
        for (a, pa), (b, pb) in itertools.combinations(zip(self.names, poses), 2):
            self.assertGreater(math.dist(pa, pb), 1e-3, f"{a} and {b} at one place: {pa}")


if __name__ == "__main__":
    rostest.rosrun("dual_memory_policy", "check_fleet", FleetFramesTest)

#!/usr/bin/env python3
"""rostest: odometry frames and the tf2 tree map -> uav0/odom -> uav0/base_link -> uav0/laser,
with uav0/base_stabilized (yaw only) a child of uav0/odom."""
import math
import unittest

import rospy
import rostest
import tf2_ros
import yaml
from nav_msgs.msg import Odometry


def quat_to_rpy(q) -> tuple:
    roll = math.atan2(2.0 * (q.w * q.x + q.y * q.z), 1.0 - 2.0 * (q.x * q.x + q.y * q.y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (q.w * q.y - q.z * q.x))))
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return roll, pitch, yaw


class TestFrames(unittest.TestCase):
    buffer: tf2_ros.Buffer = None

    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_frames")
        cls.buffer = tf2_ros.Buffer(rospy.Duration(10.0))
        cls.listener = tf2_ros.TransformListener(cls.buffer)
        cls.odom = rospy.wait_for_message("/uav0/mavros/local_position/odom", Odometry, timeout=30.0)

    def lookup(self, parent: str, child: str, stamp: rospy.Time = rospy.Time(0)):
        return self.buffer.lookup_transform(parent, child, stamp, rospy.Duration(10.0))

    def test_odometry_frames(self) -> None:
        self.assertEqual(self.odom.header.frame_id, "uav0/odom")
        self.assertEqual(self.odom.child_frame_id, "uav0/base_link")
        p = self.odom.pose.pose.position
        self.assertTrue(all(math.isfinite(v) for v in (p.x, p.y, p.z)))
        self.assertGreater(p.z, 0.5)  # starts hovering at the layout's start altitude

    def test_static_links_are_identity(self) -> None:
        for parent, child in (("map", "uav0/odom"), ("uav0/base_link", "uav0/laser")):
            t = self.lookup(parent, child).transform
            self.assertEqual((t.translation.x, t.translation.y, t.translation.z), (0.0, 0.0, 0.0))
            self.assertEqual((t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w), (0.0, 0.0, 0.0, 1.0))

    def test_chain_map_to_laser_resolves_to_odometry_pose(self) -> None:
        odom = rospy.wait_for_message("/uav0/mavros/local_position/odom", Odometry, timeout=10.0)
        t = self.lookup("map", "uav0/laser", odom.header.stamp).transform
        p = odom.pose.pose.position
        self.assertAlmostEqual(t.translation.x, p.x, places=6)
        self.assertAlmostEqual(t.translation.y, p.y, places=6)
        self.assertAlmostEqual(t.translation.z, p.z, places=6)

    def test_base_stabilized_is_yaw_only_child_of_odom(self) -> None:
        odom = rospy.wait_for_message("/uav0/mavros/local_position/odom", Odometry, timeout=10.0)
        stab = self.lookup("uav0/odom", "uav0/base_stabilized", odom.header.stamp).transform
        body = self.lookup("uav0/odom", "uav0/base_link", odom.header.stamp).transform
        roll, pitch, yaw = quat_to_rpy(stab.rotation)
        self.assertAlmostEqual(roll, 0.0, places=9)
        self.assertAlmostEqual(pitch, 0.0, places=9)
        self.assertAlmostEqual(yaw, quat_to_rpy(body.rotation)[2], places=6)
        self.assertAlmostEqual(stab.translation.x, body.translation.x, places=9)
        self.assertAlmostEqual(stab.translation.z, body.translation.z, places=9)
        frames = yaml.safe_load(self.buffer.all_frames_as_yaml())
        self.assertEqual(frames["uav0/base_stabilized"]["parent"], "uav0/odom")
        self.assertEqual(frames["uav0/base_link"]["parent"], "uav0/odom")
        self.assertEqual(frames["uav0/laser"]["parent"], "uav0/base_link")
        self.assertEqual(frames["uav0/odom"]["parent"], "map")


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_frames", TestFrames)

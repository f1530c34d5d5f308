#!/usr/bin/env python3
"""rostest: /uav0/scan has the LaserScan layout of DESIGN 4.1 (360 beams, limits, REP-117)."""
import math
import unittest

import rospy
import rostest
from sensor_msgs.msg import LaserScan


class TestScanFormat(unittest.TestCase):
    scans: list = []

    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_scan_format")
        cls.scans = [rospy.wait_for_message("/uav0/scan", LaserScan, timeout=30.0) for _ in range(5)]

    def test_scan_has_360_beams_over_full_circle(self) -> None:
        for s in self.scans:
            self.assertEqual(len(s.ranges), 360)
            self.assertAlmostEqual(s.angle_min, -math.pi, places=6)
            self.assertAlmostEqual(s.angle_max, math.pi - 2.0 * math.pi / 360.0, places=5)
            self.assertAlmostEqual(s.angle_increment, 2.0 * math.pi / 360.0, places=7)
            self.assertAlmostEqual(s.angle_min + 359 * s.angle_increment, s.angle_max, places=5)

    def test_scan_range_limits_and_frame(self) -> None:
        for s in self.scans:
            self.assertAlmostEqual(s.range_min, 0.06, places=6)
            self.assertAlmostEqual(s.range_max, 5.0, places=6)
            self.assertEqual(s.header.frame_id, "uav0/laser")
            self.assertGreater(s.header.stamp.to_sec(), 0.0)

    def test_ranges_are_within_limits_or_signed_inf(self) -> None:
        for s in self.scans:
            finite = 0
            for r in s.ranges:
                self.assertFalse(math.isnan(r))
                if math.isinf(r):
                    continue
                finite += 1
                self.assertGreaterEqual(r, s.range_min)
                self.assertLessEqual(r, s.range_max)
            # The side walls are 2 m from the corridor centre: some beams must hit something.
            self.assertGreater(finite, 0)

    def test_successive_scans_have_increasing_stamps(self) -> None:
        stamps = [s.header.stamp for s in self.scans]
        for a, b in zip(stamps, stamps[1:]):
            self.assertGreater(b, a)


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "check_scan_format", TestScanFormat)

#!/usr/bin/env python3
"""rostest (reconfigure.test): dynamic_reconfigure of /uav0/uav_sim/world and /uav0/uav_sim/lidar
on a realtime simulator flying dynamic layout 7 without a pilot (it hovers). The scene markers
give the obstacle and mover counts, viz/movers the movers' speed, consecutive scans the lidar
noise. A change applies from the next episode (reset_episode) and never to the running one; NaN,
which dynamic_reconfigure's clamping lets through, is refused with a warning and changes nothing."""
import math
import statistics
import time
import unittest
from typing import Dict, List, Tuple

import rospy
import rostest
from dynamic_reconfigure.client import Client
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import LaserScan
from uav_nav_msgs.srv import ResetEpisode, ResetEpisodeRequest
from visualization_msgs.msg import MarkerArray

from check_util import Collector

NS = "/uav0"
NEW_WORLD = {"obstacle_density_per_m2": 0.1, "moving_obstacle_count": 3, "moving_obstacle_speed_mps": 2.0}
NEW_NOISE_M = 0.1


def scene_counts(scene: MarkerArray) -> Tuple[int, int]:
    """(static obstacles, mover lanes) of a viz/scene message."""
    obstacles = sum(1 for m in scene.markers if m.ns == "obstacles")
    lanes = sum(len(m.points) // 2 for m in scene.markers if m.ns == "mover_lanes")
    return obstacles, lanes


def mover_speed(frames: List[MarkerArray]) -> float:
    """Median over consecutive viz/movers messages of the fastest mover's |dy| / dt (movers move
    along y; one of them may be bouncing)."""
    speeds = []
    for a, b in zip(frames, frames[1:]):
        if len(a.markers) != len(b.markers) or not a.markers:
            continue
        dt = (b.markers[0].header.stamp - a.markers[0].header.stamp).to_sec()
        if dt <= 0.0:
            continue
        speeds.append(max(abs(mb.pose.position.y - ma.pose.position.y)
                          for ma, mb in zip(a.markers, b.markers)) / dt)
    return statistics.median(speeds)


def scan_noise(scans: List[LaserScan]) -> float:
    """Median |r_t - r_t-1| over the beams finite in two consecutive scans of a hovering vehicle:
    about 0.95 x the noise's standard deviation."""
    diffs = []
    for a, b in zip(scans, scans[1:]):
        diffs += [abs(rb - ra) for ra, rb in zip(a.ranges, b.ranges) if math.isfinite(ra) and math.isfinite(rb)]
    return statistics.median(diffs)


class TestReconfigure(unittest.TestCase):
    @classmethod
    def setUpClass(cls) -> None:
        rospy.init_node("check_reconfigure")
        cls.scenes = Collector(NS + "/viz/scene", MarkerArray)
        cls.movers = Collector(NS + "/viz/movers", MarkerArray)
        cls.scans = Collector(NS + "/scan", LaserScan)
        cls.logs = Collector("/rosout", Log)
        rospy.wait_for_service(NS + "/reset_episode", timeout=30.0)
        cls.reset = rospy.ServiceProxy(NS + "/reset_episode", ResetEpisode)
        cls.world = Client(NS + "/uav_sim/world", timeout=30.0)
        cls.lidar = Client(NS + "/uav_sim/lidar", timeout=30.0)

    def next_episode(self) -> MarkerArray:
        """Starts the next episode (same layout); returns its scene."""
        n = self.scenes.count()
        self.assertTrue(self.reset(ResetEpisodeRequest(layout_id=-1, seed=0)).success)
        self.assertTrue(self.scenes.wait_count(n + 1, 10.0), "no scene for the new episode")
        return self.scenes.all()[-1]

    def observe(self, seconds: float) -> Tuple[float, float, int]:
        """(mover speed, scan noise, movers drawn) over the next `seconds` of the episode."""
        m0, s0 = self.movers.count(), self.scans.count()
        time.sleep(seconds)
        frames = self.movers.all()[m0:]
        self.assertGreater(len(frames), 10)
        return mover_speed(frames), scan_noise(self.scans.all()[s0:]), len(frames[-1].markers)

    def warnings_since(self, n: int) -> List[str]:
        return [m.msg for m in self.logs.all()[n:] if m.level >= Log.WARN and "reconfigure refused" in m.msg]

    def test_reconfigure_takes_the_next_episode(self) -> None:
        self.assertTrue(self.scenes.wait_count(1, 30.0), "no scene")
        self.assertEqual(scene_counts(self.scenes.all()[-1]), (6, 6))  # 0.05 /m^2 x 120 m^2, 6 movers
        speed, noise, drawn = self.observe(3.0)
        self.assertAlmostEqual(speed, 1.0, delta=0.25)
        self.assertLess(noise, 0.03)
        self.assertEqual(drawn, 6)

        got: Dict[str, float] = self.world.update_configuration(NEW_WORLD)
        for name, value in NEW_WORLD.items():
            self.assertEqual(got[name], value, name)
        self.assertEqual(self.lidar.update_configuration({"noise_sd_m": NEW_NOISE_M})["noise_sd_m"], NEW_NOISE_M)
        self.assertEqual(rospy.get_param(NS + "/uav_sim/world/moving_obstacle_count"), 3)

        # The running episode goes on unchanged.
        scenes_before = self.scenes.count()
        speed, noise, drawn = self.observe(3.0)
        self.assertEqual(self.scenes.count(), scenes_before, "a new scene mid-episode")
        self.assertAlmostEqual(speed, 1.0, delta=0.25)
        self.assertLess(noise, 0.03)
        self.assertEqual(drawn, 6)

        # The next one has the new parameters.
        self.assertEqual(scene_counts(self.next_episode()), (12, 3))
        speed, noise, drawn = self.observe(3.0)
        self.assertAlmostEqual(speed, 2.0, delta=0.4)
        self.assertGreater(noise, 0.06)
        self.assertEqual(drawn, 3)

        # NaN passes dynamic_reconfigure's clamping; the core refuses it: previous values back.
        logs = self.logs.count()
        got = self.world.update_configuration({"moving_obstacle_speed_mps": float("nan")})
        self.assertEqual(got["moving_obstacle_speed_mps"], 2.0)
        self.assertEqual(self.lidar.update_configuration({"noise_sd_m": float("nan")})["noise_sd_m"], NEW_NOISE_M)
        deadline = time.monotonic() + 5.0
        while len(self.warnings_since(logs)) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        refused = self.warnings_since(logs)
        self.assertEqual(len(refused), 2, refused)
        self.assertIn("moving_obstacle_speed_mps must be in [0, 3]", refused[0])
        self.assertIn("lidar_noise_sd_m must be in [0, 0.2]", refused[1])
        self.assertEqual(rospy.get_param(NS + "/uav_sim/world/moving_obstacle_speed_mps"), 2.0)
        self.assertEqual(self.world.get_configuration(timeout=5.0)["moving_obstacle_speed_mps"], 2.0)

        self.assertEqual(scene_counts(self.next_episode()), (12, 3))
        speed, noise, drawn = self.observe(3.0)
        self.assertAlmostEqual(speed, 2.0, delta=0.4)
        self.assertGreater(noise, 0.06)
        self.assertEqual(drawn, 3)


if __name__ == "__main__":
    rostest.rosrun("uav_sim", "reconfigure", TestReconfigure)

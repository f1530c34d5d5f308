#!/usr/bin/env python3
"""Scripted pilot for `make fly PILOT=scripted`: flies the corridor towards the episode's goal over the real
MAVROS setpoint topic (episode_monitor.py prints the outcomes). A proportional pull towards a waypoint
on the way to the goal, steered through the freest gap seen by the lidar; it need not always
succeed. Not a learning component: it exists to exercise the simulator's ROS interface.

Params: ~cruise_mps (2.0).
"""
import math
import sys
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np
import rospy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan
from uav_nav_msgs.msg import EpisodeStep


@dataclass
class PilotConfig:
    cruise_mps: float = 2.0          # forward speed in free space (the action limit is 3 m/s)
    lookahead_m: float = 3.0         # waypoint distance ahead along the line to the goal
    tube_half_width_m: float = 0.5   # vehicle radius 0.3 m + margin: a direction must keep this free
    free_enough_m: float = 2.5       # a direction this free is as good as an open one
    turn_penalty: float = 1.0        # per rad away from the previous direction (hysteresis)
    stop_distance_m: float = 0.6     # free distance at which forward speed reaches zero
    k_altitude: float = 1.0          # vz = k * altitude error
    k_yaw: float = 1.5               # yaw rate = k * bearing of the chosen direction
    max_vx_mps: float = 3.0
    max_vy_mps: float = 1.0
    max_vz_mps: float = 1.0
    max_wz_radps: float = 1.0


def yaw_of(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def free_distances(points: np.ndarray, directions: np.ndarray, half_width_m: float, max_m: float) -> np.ndarray:
    """For each direction (unit vectors, D x 2), how far a tube of the given half-width reaches
    before it meets one of the lidar points (N x 2, body frame)."""
    along = directions @ points.T                                   # D x N
    across = np.abs(directions[:, 0:1] * points[:, 1] - directions[:, 1:2] * points[:, 0])
    blocking = (along > 0.0) & (across < half_width_m)
    reach = np.where(blocking, along - np.sqrt(np.maximum(half_width_m ** 2 - across ** 2, 0.0)), max_m)
    return np.clip(reach.min(axis=1), 0.0, max_m)


def choose_direction(cfg: PilotConfig, ranges: np.ndarray, angles: np.ndarray, goal_bearing: float,
                     previous: float) -> Tuple[float, float]:
    """(bearing, free distance) of the direction to fly in base_stabilized: the one closest to the
    goal's bearing among those whose tube is free enough, else the freest one."""
    hit = np.isfinite(ranges)
    points = np.stack([ranges[hit] * np.cos(angles[hit]), ranges[hit] * np.sin(angles[hit])], axis=1)
    candidates = np.radians(np.arange(-180.0, 180.0, 5.0))
    dirs = np.stack([np.cos(candidates), np.sin(candidates)], axis=1)
    free = free_distances(points, dirs, cfg.tube_half_width_m, 5.0)
    off_goal = np.abs(np.angle(np.exp(1j * (candidates - goal_bearing))))
    turn = np.abs(np.angle(np.exp(1j * (candidates - previous))))
    score = np.minimum(free, cfg.free_enough_m) * 2.0 - off_goal - cfg.turn_penalty * turn
    best = int(np.argmax(score))
    return float(candidates[best]), float(free[best])


class WaypointPilot:
    def __init__(self, cfg: PilotConfig) -> None:
        self.cfg = cfg
        self.odom: Optional[Odometry] = None
        self.goal: Optional[np.ndarray] = None
        self.previous_heading = 0.0  # direction chosen last, in odom
        self.pub = rospy.Publisher("mavros/setpoint_velocity/cmd_vel", TwistStamped, queue_size=10)
        rospy.Subscriber("mavros/local_position/odom", Odometry, self.on_odom, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber("episode", EpisodeStep, self.on_episode, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber("scan", LaserScan, self.on_scan, queue_size=1, tcp_nodelay=True)

    def on_odom(self, msg: Odometry) -> None:
        self.odom = msg

    def on_episode(self, msg: EpisodeStep) -> None:
        self.goal = np.array([msg.goal.x, msg.goal.y, msg.goal.z])

    def on_scan(self, scan: LaserScan) -> None:
        if self.odom is None or self.goal is None:
            return
        p = self.odom.pose.pose.position
        yaw = yaw_of(self.odom.pose.pose.orientation)
        pos = np.array([p.x, p.y, p.z])
        to_goal = self.goal - pos
        # Waypoint: lookahead along +x on the line towards the goal, the goal itself when close.
        ahead = min(self.cfg.lookahead_m, max(to_goal[0], 0.0))
        frac = ahead / to_goal[0] if to_goal[0] > 1e-6 else 1.0
        waypoint = pos + frac * to_goal if np.linalg.norm(to_goal[:2]) > self.cfg.lookahead_m else self.goal
        d = waypoint - pos
        c, s = math.cos(-yaw), math.sin(-yaw)
        goal_body = np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])
        ranges = np.asarray(scan.ranges, dtype=np.float64)
        angles = scan.angle_min + scan.angle_increment * np.arange(len(ranges))
        goal_bearing = math.atan2(goal_body[1], goal_body[0])
        previous = self.previous_heading - yaw
        bearing, free = choose_direction(self.cfg, ranges, angles, goal_bearing, previous)
        self.previous_heading = yaw + bearing
        speed = min(self.cfg.cruise_mps, max(0.0, free - self.cfg.stop_distance_m),
                    float(np.linalg.norm(goal_body)))  # slow down at the goal and before walls
        # Face the direction of travel (vy is limited to 1 m/s) and fly forward once roughly aligned.
        vx = speed * math.cos(bearing) * max(0.0, math.cos(bearing))
        vy = speed * math.sin(bearing)

        cmd = TwistStamped()
        cmd.header.stamp = scan.header.stamp  # answers this scan (lockstep-compatible)
        prefix = scan.header.frame_id.rpartition("/")[0]
        cmd.header.frame_id = prefix + "/base_stabilized" if prefix else "base_stabilized"
        cmd.twist.linear.x = float(np.clip(vx, -self.cfg.max_vx_mps, self.cfg.max_vx_mps))
        cmd.twist.linear.y = float(np.clip(vy, -self.cfg.max_vy_mps, self.cfg.max_vy_mps))
        cmd.twist.linear.z = float(np.clip(self.cfg.k_altitude * to_goal[2], -self.cfg.max_vz_mps, self.cfg.max_vz_mps))
        cmd.twist.angular.z = float(np.clip(self.cfg.k_yaw * bearing, -self.cfg.max_wz_radps, self.cfg.max_wz_radps))
        self.pub.publish(cmd)


def main() -> int:
    rospy.init_node("waypoint_pilot")
    cfg = PilotConfig(cruise_mps=float(rospy.get_param("~cruise_mps", PilotConfig.cruise_mps)))
    WaypointPilot(cfg)
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())

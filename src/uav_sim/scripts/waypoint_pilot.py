#!/usr/bin/env python3
"""Scripted pilot for `make fly`: flies the corridor towards the episode's goal over the real
MAVROS setpoint topic and prints each episode's outcome. A proportional pull towards a waypoint
on the way to the goal, steered through the freest gap seen by the lidar; it need not always
succeed. Not a learning component: it exists to exercise the simulator's ROS interface.

Params: ~episodes (stop after this many finished episodes; 0 = forever), ~cruise_mps (2.0).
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
    lookahead_m: float = 3.0         # waypoint distance ahead along the corridor
    clearance_m: float = 1.2         # a direction is free if nothing is closer along it
    sector_half_width_rad: float = math.radians(20.0)  # beams considered around a direction
    repulse_within_m: float = 0.8    # push away from anything this close
    repulse_gain: float = 0.6
    k_altitude: float = 1.0          # vz = k * altitude error
    k_yaw: float = 1.0               # hold the heading along +x
    max_vx_mps: float = 3.0
    max_vy_mps: float = 1.0
    max_vz_mps: float = 1.0
    max_wz_radps: float = 1.0


def yaw_of(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def choose_velocity(cfg: PilotConfig, ranges: np.ndarray, angles: np.ndarray,
                    goal_body: np.ndarray) -> Tuple[float, float]:
    """Horizontal velocity (vx, vy) in base_stabilized: head for the free direction closest to the
    goal's bearing, slow down when the best gap is tight, and push off very close returns."""
    r = np.where(np.isposinf(ranges) | np.isnan(ranges), 5.0, ranges)
    r = np.where(np.isneginf(r), 0.0, r)
    goal_bearing = math.atan2(goal_body[1], goal_body[0])
    candidates = np.radians(np.arange(-90.0, 91.0, 5.0))
    best, best_score, best_clear = 0.0, -np.inf, 0.0
    for theta in candidates:
        diff = np.abs(np.angle(np.exp(1j * (angles - theta))))
        clear = float(r[diff <= cfg.sector_half_width_rad].min())
        score = math.cos(theta - goal_bearing) + (0.0 if clear >= cfg.clearance_m else -10.0 + clear)
        if score > best_score:
            best, best_score, best_clear = theta, score, clear
    speed = cfg.cruise_mps * min(1.0, max(0.2, (best_clear - 0.4) / cfg.clearance_m))
    speed = min(speed, max(0.3, float(np.linalg.norm(goal_body[:2]))))  # slow down at the goal
    v = speed * np.array([math.cos(best), math.sin(best)])
    close = r < cfg.repulse_within_m
    if close.any():
        push = -(cfg.repulse_within_m - r[close])[:, None] * np.stack(
            [np.cos(angles[close]), np.sin(angles[close])], axis=1)
        v += cfg.repulse_gain * push.sum(axis=0)
    return float(v[0]), float(v[1])


class WaypointPilot:
    def __init__(self, cfg: PilotConfig, episodes: int) -> None:
        self.cfg = cfg
        self.episodes_wanted = episodes
        self.finished = 0
        self.odom: Optional[Odometry] = None
        self.goal: Optional[np.ndarray] = None
        self.episode_id: Optional[int] = None
        self.episode_return = 0.0
        self.pub = rospy.Publisher("mavros/setpoint_velocity/cmd_vel", TwistStamped, queue_size=10)
        rospy.Subscriber("mavros/local_position/odom", Odometry, self.on_odom, queue_size=10, tcp_nodelay=True)
        rospy.Subscriber("episode", EpisodeStep, self.on_episode, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber("scan", LaserScan, self.on_scan, queue_size=1, tcp_nodelay=True)

    def on_odom(self, msg: Odometry) -> None:
        self.odom = msg

    def on_episode(self, msg: EpisodeStep) -> None:
        if msg.episode_id != self.episode_id:
            self.episode_id = msg.episode_id
            self.episode_return = 0.0
        self.episode_return += msg.reward
        self.goal = np.array([msg.goal.x, msg.goal.y, msg.goal.z])
        if not (msg.terminated or msg.truncated):
            return
        if msg.reached_goal:
            outcome = "success"
        elif msg.out_of_bounds:
            outcome = "out-of-bounds"
        elif msg.crashed:
            outcome = "crash"
        else:
            outcome = "timeout"
        self.finished += 1
        print(f"episode {msg.episode_id} layout {msg.layout_id}: {outcome} after {msg.step} steps, "
              f"return {self.episode_return:.1f}", flush=True)
        if self.episodes_wanted and self.finished >= self.episodes_wanted:
            rospy.signal_shutdown(f"{self.finished} episodes flown")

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
        vx, vy = choose_velocity(self.cfg, ranges, angles, goal_body)

        cmd = TwistStamped()
        cmd.header.stamp = scan.header.stamp  # answers this scan (lockstep-compatible)
        prefix = scan.header.frame_id.rpartition("/")[0]
        cmd.header.frame_id = prefix + "/base_stabilized" if prefix else "base_stabilized"
        cmd.twist.linear.x = float(np.clip(vx, -self.cfg.max_vx_mps, self.cfg.max_vx_mps))
        cmd.twist.linear.y = float(np.clip(vy, -self.cfg.max_vy_mps, self.cfg.max_vy_mps))
        cmd.twist.linear.z = float(np.clip(self.cfg.k_altitude * to_goal[2], -self.cfg.max_vz_mps, self.cfg.max_vz_mps))
        cmd.twist.angular.z = float(np.clip(-self.cfg.k_yaw * yaw, -self.cfg.max_wz_radps, self.cfg.max_wz_radps))
        self.pub.publish(cmd)


def main() -> int:
    rospy.init_node("waypoint_pilot")
    cfg = PilotConfig(cruise_mps=float(rospy.get_param("~cruise_mps", PilotConfig.cruise_mps)))
    WaypointPilot(cfg, int(rospy.get_param("~episodes", 3)))
    rospy.spin()
    return 0


if __name__ == "__main__":
    sys.exit(main())

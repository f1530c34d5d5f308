"""A recorded flight (launch/record.launch, `record:=true`): the topics a flight bag holds, and
the episodes read back from one, per vehicle namespace, with the scene each was flown in.

An episode is assembled from the simulator's `<ns>/episode` messages (EpisodeStep, one per
control step; the terminal one carries the outcome), its positions from the odometry of the same
stamps, and its obstacles from the latched `<ns>/viz/scene` MarkerArray that uav_sim_node stamps
with the episode's step 0 (docs/ros_api.md). A bag that starts mid-episode still holds that
episode's scene (the topic is latched) and its steps from the first one recorded on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from ppo_trainer.lcm_codec import OUTCOME_NAMES

# Topics of one vehicle, relative to its namespace, and the global ones.
VEHICLE_TOPICS = ("scan", "mavros/local_position/odom", "episode", "mavros/setpoint_velocity/cmd_vel",
                  "viz/scene", "viz/movers", "viz/path", "policy/viz")
GLOBAL_TOPICS = ("/tf", "/tf_static")
EPISODE_TOPIC, ODOM_TOPIC, SCENE_TOPIC, MOVERS_TOPIC = "episode", "mavros/local_position/odom", "viz/scene", "viz/movers"
EPISODE_TYPE = "uav_nav_msgs/EpisodeStep"

# visualization_msgs/Marker constants and uav_sim's marker namespaces (uav_sim/scene_markers.hpp).
CUBE, CYLINDER, SPHERE, LINE_LIST, ADD = 1, 3, 2, 5, 0
CORRIDOR_NS, OBSTACLE_NS, LANE_NS, GOAL_NS, MOVER_NS = "corridor", "obstacles", "mover_lanes", "goal", "movers"


def record_topics(namespaces: Sequence[str]) -> List[str]:
    """Every topic a flight bag records for these vehicle namespaces (with or without slashes)."""
    topics = []
    for ns in namespaces:
        ns = ns.strip("/")
        topics += [f"/{ns}/{t}" if ns else f"/{t}" for t in VEHICLE_TOPICS]
    return topics + list(GLOBAL_TOPICS)


@dataclass
class Footprint:
    """A full-height obstacle's floor footprint: a box (full sizes, yaw) or a cylinder."""
    shape: str  # "box" | "cylinder"
    x: float
    y: float
    size_x: float  # box: full extent along its local x; cylinder: diameter
    size_y: float
    yaw: float = 0.0


@dataclass
class Scene:
    """The corridor, static obstacles, mover lanes and goal of one episode (viz/scene)."""
    stamp_ns: int
    length: float = 0.0
    width: float = 0.0
    height: float = 0.0
    obstacles: List[Footprint] = field(default_factory=list)
    lanes: List[Tuple[float, float, float]] = field(default_factory=list)  # (x, y_min, y_max)
    goal: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    goal_radius: float = 0.0


@dataclass
class FlownEpisode:
    """One episode of one vehicle as the bag holds it."""
    vehicle: str
    episode_id: int
    layout_id: int
    goal: Tuple[float, float, float]
    first_step: int = -1                 # the first step recorded (0: the whole episode)
    last_step: int = -1
    outcome: Optional[str] = None        # None: the bag ends before the episode does
    episode_return: float = 0.0          # sum of the recorded steps' rewards
    collisions: int = 0
    stamps_ns: List[int] = field(default_factory=list)
    positions: Optional[np.ndarray] = None  # (n, 3) at the recorded steps with odometry
    scene: Optional[Scene] = None
    movers_at_end: List[Tuple[float, float, float]] = field(default_factory=list)  # (x, y, radius)

    @property
    def complete(self) -> bool:
        return self.first_step == 0 and self.outcome is not None


def _yaw(q: Any) -> float:  # geometry_msgs/Quaternion
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def scene_from_markers(msg: Any) -> Scene:  # visualization_msgs/MarkerArray
    """A Scene from a viz/scene MarkerArray; its stamp is the episode's step 0."""
    markers = [m for m in msg.markers if m.action == ADD]
    stamp = msg.markers[0].header.stamp.to_nsec() if msg.markers else 0
    scene = Scene(stamp_ns=stamp)
    for m in markers:
        p = m.pose.position
        if m.ns == CORRIDOR_NS and m.id == 0:  # the floor slab
            scene.length = p.x + 0.5 * m.scale.x
        elif m.ns == CORRIDOR_NS:  # a side wall: its inner face is the corridor's edge
            scene.width = 2.0 * (abs(p.y) - 0.5 * m.scale.y)
            scene.height = m.scale.z
        elif m.ns == OBSTACLE_NS:
            shape = "box" if m.type == CUBE else "cylinder"
            yaw = _yaw(m.pose.orientation) if shape == "box" else 0.0
            scene.obstacles.append(Footprint(shape, p.x, p.y, m.scale.x, m.scale.y, yaw))
        elif m.ns == LANE_NS:
            pts = m.points
            scene.lanes += [(a.x, min(a.y, b.y), max(a.y, b.y)) for a, b in zip(pts[0::2], pts[1::2])]
        elif m.ns == GOAL_NS:
            scene.goal, scene.goal_radius = (p.x, p.y, p.z), 0.5 * m.scale.x
    return scene


def vehicle_of(topic: str, leaf: str) -> Optional[str]:
    """"uav0" for "/uav0/episode" with leaf "episode"; "" for "/episode"; None if not that leaf."""
    suffix = "/" + leaf
    if not topic.endswith(suffix):
        return None
    return topic[: -len(suffix)].strip("/")


def assemble(messages: Iterable[Tuple[str, Any]]) -> List[FlownEpisode]:
    """Episodes from (topic, message) pairs in bag order, ordered by vehicle and episode id."""
    episodes: Dict[Tuple[str, int], FlownEpisode] = {}
    step_owner: Dict[Tuple[str, int], FlownEpisode] = {}   # (vehicle, stamp) -> episode
    odometry: Dict[Tuple[str, int], Tuple[float, float, float]] = {}
    scenes: Dict[str, List[Scene]] = {}
    movers: Dict[Tuple[str, int], List[Tuple[float, float, float]]] = {}
    for topic, msg in messages:
        if (v := vehicle_of(topic, EPISODE_TOPIC)) is not None:
            key = (v, msg.episode_id)
            ep = episodes.get(key)
            if ep is None:
                ep = episodes[key] = FlownEpisode(v, msg.episode_id, msg.layout_id, (msg.goal.x, msg.goal.y, msg.goal.z))
            stamp = msg.header.stamp.to_nsec()
            if (v, stamp) in step_owner or ep.outcome is not None:
                continue  # a re-published observation (lockstep), or steps after the end
            step_owner[(v, stamp)] = ep
            if ep.first_step < 0:
                ep.first_step = msg.step
            ep.last_step = msg.step
            ep.stamps_ns.append(stamp)
            if msg.step > 0:  # step 0 has no transition (reward 0)
                ep.episode_return += msg.reward
                ep.collisions += int(msg.collided)
            if msg.terminated or msg.truncated:
                ep.outcome = OUTCOME_NAMES[msg.outcome] if msg.outcome < len(OUTCOME_NAMES) else f"outcome {msg.outcome}"
        elif (v := vehicle_of(topic, ODOM_TOPIC)) is not None:
            p = msg.pose.pose.position
            odometry[(v, msg.header.stamp.to_nsec())] = (p.x, p.y, p.z)
        elif (v := vehicle_of(topic, SCENE_TOPIC)) is not None:
            scenes.setdefault(v, []).append(scene_from_markers(msg))
        elif (v := vehicle_of(topic, MOVERS_TOPIC)) is not None:
            drawn = [m for m in msg.markers if m.action == ADD and m.ns == MOVER_NS]
            if drawn:
                movers[(v, drawn[0].header.stamp.to_nsec())] = [
                    (m.pose.position.x, m.pose.position.y, 0.5 * m.scale.x) for m in drawn]

    out = sorted(episodes.values(), key=lambda e: (e.vehicle, e.episode_id))
    for ep in out:
        points = [odometry[(ep.vehicle, s)] for s in ep.stamps_ns if (ep.vehicle, s) in odometry]
        ep.positions = np.asarray(points, dtype=float).reshape(-1, 3)
        first = ep.stamps_ns[0]
        candidates = [s for s in scenes.get(ep.vehicle, []) if s.stamp_ns <= first]
        ep.scene = max(candidates, key=lambda s: s.stamp_ns) if candidates else None
        if ep.outcome is not None:
            ep.movers_at_end = movers.get((ep.vehicle, ep.stamps_ns[-1]), [])
    return out


def read_bag(path: str) -> List[FlownEpisode]:
    """The episodes of every vehicle in a flight bag."""
    import rosbag  # Debian's python3-rosbag; imported here so that assemble() needs no ROS

    with rosbag.Bag(path) as bag:
        info = bag.get_type_and_topic_info().topics
        wanted = [t for t in info if vehicle_of(t, EPISODE_TOPIC) is not None or vehicle_of(t, ODOM_TOPIC) is not None
                  or vehicle_of(t, SCENE_TOPIC) is not None or vehicle_of(t, MOVERS_TOPIC) is not None]
        return assemble((topic, msg) for topic, msg, _ in bag.read_messages(topics=wanted))

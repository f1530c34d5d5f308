"""ppo_trainer.flight_bag and bag_report on a bag written here with rosbag (the messages
uav_sim_node publishes, built by hand): episodes from the episode topic (re-published
observations counted once, a late-caught and an unfinished episode), positions from the
odometry of the same stamps, the scene of each episode from the latched viz/scene markers
(a rotated box, a cylinder, mover lanes, the goal), and the report's lines and figure."""

from __future__ import annotations

import math
import os
from typing import List

import pytest

rosbag = pytest.importorskip("rosbag")
import rospy  # noqa: E402
from geometry_msgs.msg import Point  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from uav_nav_msgs.msg import EpisodeStep  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from ppo_trainer import bag_report  # noqa: E402
from ppo_trainer.flight_bag import read_bag, record_topics  # noqa: E402

NS = "/uav0"


def stamp(k: int) -> rospy.Time:
    return rospy.Time(0, 50_000_000 * (k + 1))


def marker(ns: str, mid: int, mtype: int, x: float, y: float, z: float, sx: float, sy: float, sz: float,
           yaw: float = 0.0) -> Marker:
    m = Marker(ns=ns, id=mid, type=mtype, action=Marker.ADD)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = x, y, z
    m.pose.orientation.z, m.pose.orientation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    m.scale.x, m.scale.y, m.scale.z = sx, sy, sz
    return m


def scene(k: int, goal_y: float) -> MarkerArray:
    markers = [Marker(action=Marker.DELETEALL),
               marker("corridor", 0, Marker.CUBE, 15.0, 0.0, -0.01, 30.0, 4.4, 0.02),
               marker("corridor", 1, Marker.CUBE, 15.0, -2.1, 2.5, 30.0, 0.2, 5.0),
               marker("corridor", 2, Marker.CUBE, 15.0, 2.1, 2.5, 30.0, 0.2, 5.0),
               marker("obstacles", 0, Marker.CUBE, 8.0, 0.5, 2.5, 1.0, 0.6, 5.0, yaw=0.4),
               marker("obstacles", 1, Marker.CYLINDER, 14.0, -0.7, 2.5, 0.8, 0.8, 5.0),
               marker("mover_lanes", 0, Marker.LINE_LIST, 0.0, 0.0, 0.0, 0.04, 0.0, 0.0),
               marker("goal", 0, Marker.SPHERE, 28.5, goal_y, 1.5, 0.6, 0.6, 0.6)]
    markers[6].points = [Point(20.0, -1.3, 0.0), Point(20.0, 1.3, 0.0)]
    for m in markers:
        m.header.stamp, m.header.frame_id = stamp(k), "uav0/odom"
    return MarkerArray(markers=markers)


def step(episode: int, k: int, n: int, reward: float, outcome: int = 0) -> EpisodeStep:
    m = EpisodeStep(episode_id=episode, step=n, layout_id=6, reward=reward, outcome=outcome)
    m.header.stamp = stamp(k)
    m.goal.x, m.goal.y, m.goal.z = 28.5, 0.3, 1.5
    m.terminated = outcome != 0
    m.reached_goal = outcome == 1
    m.collided = reward < -100.0
    return m


def odom(k: int) -> Odometry:
    o = Odometry()
    o.header.stamp = stamp(k)
    o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = 1.5 + k, 0.1 * k, 1.5
    return o


def write_bag(path: str) -> None:
    with rosbag.Bag(path, "w") as bag:
        def put(topic: str, msg, k: int) -> None:
            bag.write(NS + "/" + topic, msg, stamp(k))
        # Episode 4 caught late (from step 7 at bag stamp 0), ends crashed at its step 9.
        put("viz/scene", scene(-1, 0.3), 0)   # the latched scene of episode 4 (stamped with its step 0)
        for k, n in ((0, 7), (1, 8), (2, 9)):
            put("mavros/local_position/odom", odom(k), k)
            put("episode", step(4, k, n, -250.0 if n == 9 else 1.0, outcome=2 if n == 9 else 0), k)
        # Episode 5 whole: steps 0..3, step 2 re-published (lockstep), success.
        put("viz/scene", scene(3, 0.3), 3)
        for k, n in ((3, 0), (4, 1), (5, 2), (5, 2), (6, 3)):
            put("episode", step(5, k, n, 0.0 if n == 0 else 10.0 * n, outcome=1 if n == 3 else 0), k)
            put("mavros/local_position/odom", odom(k), k)
        # Episode 6: the bag ends inside it.
        put("viz/scene", scene(7, -0.5), 7)
        for k, n in ((7, 0), (8, 1)):
            put("episode", step(6, k, n, 1.0), k)
            put("mavros/local_position/odom", odom(k), k)


@pytest.fixture()
def bag_path(tmp_path) -> str:
    path = str(tmp_path / "flight.bag")
    write_bag(path)
    return path


def test_episodes_outcomes_positions_and_scenes_come_from_the_bag(bag_path: str) -> None:
    episodes = read_bag(bag_path)
    assert [(e.vehicle, e.episode_id) for e in episodes] == [("uav0", 4), ("uav0", 5), ("uav0", 6)]
    late, whole, open_ = episodes
    assert (late.outcome, late.first_step, late.last_step, late.complete) == ("crashed_floor", 7, 9, False)
    assert (whole.outcome, whole.first_step, whole.last_step, whole.complete) == ("success", 0, 3, True)
    assert whole.episode_return == pytest.approx(10.0 + 20.0 + 30.0)  # the re-published step 2 once
    assert open_.outcome is None
    assert whole.positions.shape == (4, 3)
    assert whole.positions[0].tolist() == pytest.approx([4.5, 0.3, 1.5])

    s = whole.scene
    assert s is not None and s.stamp_ns == stamp(3).to_nsec()
    assert (s.length, s.width, s.height) == pytest.approx((30.0, 4.0, 5.0))
    box, cyl = s.obstacles
    assert (box.shape, box.x, box.y, box.size_x, box.size_y) == ("box", 8.0, 0.5, 1.0, 0.6)
    assert box.yaw == pytest.approx(0.4)
    assert (cyl.shape, cyl.size_x) == ("cylinder", 0.8)
    assert s.lanes == [(20.0, -1.3, 1.3)]
    assert (s.goal, s.goal_radius) == ((28.5, 0.3, 1.5), pytest.approx(0.3))
    assert late.scene.stamp_ns == stamp(-1).to_nsec()  # its own scene, from before the bag began
    assert open_.scene.goal == (28.5, -0.5, 1.5)


def test_report_prints_each_outcome_and_draws_the_layout(bag_path: str, tmp_path, capsys) -> None:
    out = str(tmp_path / "figures")
    assert bag_report.main([bag_path, "--out", out]) == 0
    lines: List[str] = capsys.readouterr().out.splitlines()
    assert lines[:4] == [
        "uav0 episode 4 layout 6: crashed_floor after 9 steps, return -248.0, 1 collision(s), recorded from step 7",
        "uav0 episode 5 layout 6: success after 3 steps, return 60.0, 0 collision(s)",
        "uav0 episode 6 layout 6: unfinished, steps 0-1 recorded",
        "summary: 2 finished episodes, 1 successes (50 %); crashed_floor 1, success 1",
    ]
    figure = os.path.join(out, "uav0_layout6.png")
    assert lines[4] == f"figure: {figure}"
    assert os.path.getsize(figure) > 10000


def test_record_topics_name_every_topic_of_a_flight() -> None:
    topics = record_topics(["/uav1/"])
    for t in ("/uav1/scan", "/uav1/mavros/local_position/odom", "/uav1/episode",
              "/uav1/mavros/setpoint_velocity/cmd_vel", "/uav1/viz/scene", "/uav1/viz/movers", "/uav1/viz/path",
              "/tf", "/tf_static"):
        assert t in topics

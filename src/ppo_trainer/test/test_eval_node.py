"""ppo_eval_node's EpisodeFollower without a master: the sums of one episode's step messages,
and the messages it notices did not arrive (the node then flies the episode again)."""

import importlib.machinery
import importlib.util
from pathlib import Path

import pytest
import rospy
from nav_msgs.msg import Odometry
from uav_nav_msgs.msg import EpisodeStep

NODE = Path(__file__).resolve().parents[1] / "nodes" / "ppo_eval_node"


@pytest.fixture(scope="module")
def node():
    loader = importlib.machinery.SourceFileLoader("ppo_eval_node", str(NODE))
    module = importlib.util.module_from_spec(importlib.util.spec_from_loader(loader.name, loader))
    loader.exec_module(module)
    return module


def step(episode_id: int, k: int, progress: float, outcome: int = 0, collided: bool = False) -> EpisodeStep:
    m = EpisodeStep(episode_id=episode_id, step=k, reward_progress=progress, collided=collided, outcome=outcome)
    m.header.stamp = rospy.Time(0, 50_000_000 * (k + 1))
    return m


def odometry(k: int, x: float) -> Odometry:
    m = Odometry()
    m.header.stamp = rospy.Time(0, 50_000_000 * (k + 1))
    m.pose.pose.position.x = x
    return m


def test_the_follower_sums_its_episodes_steps_after_step_0(node):
    f = node.EpisodeFollower()
    f.follow(7)
    f.on_episode(step(6, 1, 100.0))  # another episode's
    for k in range(4):
        f.on_episode(step(7, k, 1.0, outcome=1 if k == 3 else 0, collided=k == 2))
        f.on_odometry(odometry(k, float(k)))
    end = f.wait_end(1.0)
    assert end.step == 3 and f.missing() == ""
    assert f.terms[node.TERMS.index("progress")] == 3.0 and f.collisions == 1


def test_a_skipped_step_or_a_missing_final_odometry_is_reported(node, monkeypatch):
    f = node.EpisodeFollower()
    f.follow(1)
    for k in (0, 1, 3, 4):  # step 2 lost
        f.on_episode(step(1, k, 1.0, outcome=6 if k == 4 else 0))
        f.on_odometry(odometry(k, 0.0))
    assert f.wait_end(1.0).step == 4
    assert f.missing() == "1 of its 4 step messages did not arrive"

    monkeypatch.setattr(node, "END_ODOMETRY_GRACE_S", 0.05)
    f.follow(2)
    for k in range(3):
        f.on_episode(step(2, k, 1.0, outcome=10 if k == 2 else 0))
    f.on_odometry(odometry(1, 0.0))  # not the final stamp's
    assert f.wait_end(5.0).step == 2
    assert f.missing() == "no odometry of its final stamp arrived within 0.05 s"


def test_silence_before_the_end_is_a_lost_end_and_a_short_wait_is_not(node, monkeypatch):
    monkeypatch.setattr(node, "STALL_S", 0.2)
    f = node.EpisodeFollower()
    f.follow(3)
    for k in range(3):  # the end, step 3, lost; the simulator is then silent
        f.on_episode(step(3, k, 1.0))
    assert f.wait_end(0.05) is None and not f.stalled  # the node's own timeout, before the stall
    assert f.wait_end(5.0) is None and f.stalled
    f.follow(4)
    assert not f.stalled
    f.on_episode(step(4, 0, 0.0))
    f.on_episode(step(4, 1, 1.0, outcome=1))
    f.on_odometry(odometry(1, 0.0))
    assert f.wait_end(5.0).step == 1 and not f.stalled

"""The curriculum (goal radius, mover speed): its advance rule, its range checks, its checkpoint state, and the
trainer carrying the stage in its announces and logs."""

import csv
import math

import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.curriculum import Curriculum, CurriculumConfig
from ppo_trainer.trainer import Trainer, TrainerConfig


def test_advances_only_on_a_full_window_of_the_current_stage_that_succeeds_often_enough():
    c = Curriculum(CurriculumConfig(goal_radius_m=[1.0, 0.6, 0.3], advance_success=0.75, window_episodes=4))
    assert (c.stage, c.goal_radius_m, c.final) == (0, 1.0, False)
    for ok in (True, True, True):
        c.observe(ok, stage=0)
    assert not c.maybe_advance()  # window not full
    c.observe(False, stage=0)
    assert c.success_rate() == 0.75 and c.maybe_advance()
    assert (c.stage, c.goal_radius_m) == (1, 0.6) and math.isnan(c.success_rate())
    for _ in range(4):
        c.observe(True, stage=0)  # late episodes of the old stage do not count
    assert not c.maybe_advance()
    for ok in (True, False, True, False):
        c.observe(ok, stage=1)
    assert not c.maybe_advance()  # 0.5 < 0.75
    for _ in range(4):
        c.observe(True, stage=1)
    assert c.maybe_advance() and c.final and c.goal_radius_m == 0.3
    for _ in range(4):
        c.observe(True, stage=2)
    assert not c.maybe_advance()  # the last stage stays


def test_no_stages_means_the_producers_own_task():
    c = Curriculum(CurriculumConfig())
    assert c.final and c.goal_radius_m == 0.0 and c.mover_speed_mps == -1.0 and not c.maybe_advance()


def test_mover_speed_stages_with_one_goal_radius_for_all():
    c = Curriculum(CurriculumConfig(goal_radius_m=[0.3], mover_speed_mps=[0.0, 0.5, 1.0], advance_success=0.5,
                                    window_episodes=2))
    seen = []
    while True:
        seen.append((c.stage, c.goal_radius_m, c.mover_speed_mps))
        c.observe(True, c.stage)
        c.observe(True, c.stage)
        if not c.maybe_advance():
            break
    assert seen == [(0, 0.3, 0.0), (1, 0.3, 0.5), (2, 0.3, 1.0)] and c.final
    only_speed = Curriculum(CurriculumConfig(mover_speed_mps=[0.5, 1.0]))
    assert (only_speed.goal_radius_m, only_speed.mover_speed_mps, only_speed.final) == (0.0, 0.5, False)


@pytest.mark.parametrize("kw,fragment", [
    ({"goal_radius_m": [1.0, 0.0]}, "out of range"),
    ({"goal_radius_m": [6.0]}, "out of range"),
    ({"goal_radius_m": [float("nan")]}, "out of range"),
    ({"goal_radius_m": [0.5, 1.0]}, "must not increase"),
    ({"mover_speed_mps": [-0.5]}, "out of range"),
    ({"mover_speed_mps": [3.5]}, "out of range"),
    ({"mover_speed_mps": [1.0, 0.5]}, "must not decrease"),
    ({"goal_radius_m": [1.0, 0.3], "mover_speed_mps": [0.0, 0.5, 1.0]}, "differ in length"),
    ({"goal_radius_m": [1.0], "advance_success": 0.0}, "advance_success"),
    ({"goal_radius_m": [1.0], "window_episodes": 0}, "window_episodes"),
])
def test_bad_configuration_is_refused_by_name(kw, fragment):
    with pytest.raises(ValueError, match=fragment):
        CurriculumConfig(**kw)


def test_checkpoint_state_round_trips_and_a_stage_out_of_range_is_refused():
    c = Curriculum(CurriculumConfig(goal_radius_m=[1.0, 0.3], window_episodes=3))
    c.stage = 1
    c.observe(True, stage=1)
    d = Curriculum(CurriculumConfig(goal_radius_m=[1.0, 0.3], window_episodes=3))
    d.load_state_dict(c.state_dict())
    assert d.stage == 1 and d.success_rate() == 1.0
    with pytest.raises(ValueError, match="stage 5 is out of range for the configured 2 stage"):
        d.load_state_dict({"stage": 5, "recent": []})


def test_trainer_announces_the_stage_and_logs_it(tmp_path):
    now = [0.0]
    cfg = TrainerConfig(variant="mlp", out_dir=str(tmp_path), steps_per_update=64, progress_bar=False,
                        resume=False, expected_producers=1,
                        curriculum=CurriculumConfig(goal_radius_m=[2.0, 0.3], mover_speed_mps=[0.5, 1.0],
                                                    advance_success=0.5, window_episodes=2))
    tr = Trainer(cfg, use_lcm=False, clock=lambda: now[0])
    assert (tr.announce.curriculum_stage, tr.announce.goal_radius_m, tr.announce.mover_speed_mps) == (0, 2.0, 0.5)
    # Two successful episodes of 32 steps at stage 0 fill the window: the next version is stage 1.
    for ep in range(2):
        tr.feed([(make_chunk(first_step=0, producer_id=1, episode_id=ep, sequence=ep, version=0, lstm_dim=0,
                             end_reason=codec.END_GOAL), True)])
    assert tr.poll() is None  # the quota grace period starts
    now[0] += 1.0
    r = tr.poll()
    assert r is not None and r.row["curriculum_stage"] == 1 and r.row["goal_radius_m"] == 0.3
    assert r.row["mover_speed_mps"] == 1.0
    assert (tr.announce.curriculum_stage, tr.announce.goal_radius_m, tr.announce.mover_speed_mps) == (1, 0.3, 1.0)
    tr.close()
    with open(tmp_path / "logs" / "episodes.csv") as f:
        assert [row["curriculum_stage"] for row in csv.DictReader(f)] == ["0", "0"]

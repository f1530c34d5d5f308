"""Training's logs: episodes.csv's outcome split, end position, layout and movers come from the
chunk that ends each episode; a resume after a kill leaves updates.csv without a hole and no torn
line, and gives a log of an older trainer the current columns."""

import csv

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.run_check import check_updates
from ppo_trainer.train_log import EPISODE_COLUMNS, UPDATE_COLUMNS, TrainLog


def test_episodes_csv_names_each_outcome_end_position_layout_and_movers(tmp_path):
    sb = SegmentBuilder(obs_dim=369, context_len=0)
    ends = [(codec.END_CRASH, 3, (4.0, -1.5, 0.25)), (codec.END_OUT_OF_BOUNDS, 8, (9.5, 0.5, 5.02)),
            (codec.END_GOAL, 1, (28.4, 0.1, 1.5)), (codec.END_TIME_LIMIT, 10, (3.0, 0.0, 1.4)),
            (codec.END_PRODUCER, 0, (2.0, 0.0, 1.5))]
    worlds = [(0, 0), (7, 6), (101, 4), (-1, -1), (3, 0)]  # (layout, movers); -1: the producer does not know
    for episode, ((reason, outcome, position), (layout, movers)) in enumerate(zip(ends, worlds)):
        sb.add(make_chunk(n=4, episode_id=episode, sequence=episode, end_reason=reason, end_outcome=outcome,
                          end_position=position, end_layout=layout, end_movers=movers), True)
    log = TrainLog(str(tmp_path))
    for ep in sb.pop_finished():
        log.log_episode(ep, update=1, wall_s=2.0)
    log.close()
    with open(tmp_path / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0].keys()) == EPISODE_COLUMNS
    assert [r["outcome"] for r in rows] == ["crashed_tilt", "out_roof", "success", "timeout", "producer"]
    assert [r["success"] for r in rows] == ["0", "0", "1", "0", "0"]
    assert [(float(r["end_x"]), float(r["end_y"]), float(r["end_z"])) for r in rows] == [p for _, _, p in ends]
    assert [(int(r["layout"]), int(r["movers"])) for r in rows] == worlds


def _update_row(update: int) -> dict:
    return {"update": update, "policy_version": update, "training_step": 512 * update, "batch_steps": 512,
            **{c: 0.5 for c in UPDATE_COLUMNS if c not in ("update", "policy_version", "training_step", "batch_steps")}}


def _update_rows(tmp_path) -> list:
    with open(tmp_path / "updates.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_resume_cuts_a_torn_row_and_puts_back_the_checkpoints_row_a_kill_kept_out(tmp_path):
    log = TrainLog(str(tmp_path))
    for u in (1, 2, 3):
        log.log_update(_update_row(u))
    log.close()
    # Killed inside the write of row 4, after checkpoint 4 (which carries row 4).
    line = ",".join(str(_update_row(4)[c]) for c in UPDATE_COLUMNS)
    with open(tmp_path / "updates.csv", "a") as f:
        f.write(line[:len(line) // 2])
    log = TrainLog(str(tmp_path), resume_after_update=4, checkpoint_row=_update_row(4))
    log.log_update(_update_row(5))
    log.close()
    rows = _update_rows(tmp_path)
    assert [r["update"] for r in rows] == ["1", "2", "3", "4", "5"]
    assert all(None not in r.values() for r in rows)
    assert check_updates(rows, 5, 5 * 512) == []


def test_resume_drops_the_rows_after_the_checkpoint_and_keeps_its_own(tmp_path):
    log = TrainLog(str(tmp_path))
    for u in (1, 2, 3):
        log.log_update(_update_row(u))
    log.close()
    log = TrainLog(str(tmp_path), resume_after_update=2, checkpoint_row={**_update_row(2), "entropy": 9.0})
    log.close()
    rows = _update_rows(tmp_path)
    assert [r["update"] for r in rows] == ["1", "2"] and rows[1]["entropy"] == "0.5"  # the file's row stays


def test_a_torn_episode_line_is_cut_before_the_next_row(tmp_path):
    sb = SegmentBuilder(obs_dim=369, context_len=0)
    for episode in range(2):
        sb.add(make_chunk(n=4, episode_id=episode, sequence=episode, end_reason=codec.END_CRASH, end_outcome=3,
                          end_position=(1.0, 0.0, 1.0)), True)
    first, second = sb.pop_finished()
    log = TrainLog(str(tmp_path))
    log.log_episode(first, update=1, wall_s=1.0)
    log.close()
    with open(tmp_path / "episodes.csv", "a") as f:
        f.write("3.5,1,1,7,")
    log = TrainLog(str(tmp_path), resume_after_update=1)
    log.log_episode(second, update=2, wall_s=2.0)
    log.close()
    with open(tmp_path / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["episode_id"] for r in rows] == ["0", "1"] and all(None not in r.values() for r in rows)


def test_resume_gives_an_episode_log_of_an_older_trainer_the_current_columns(tmp_path):
    old = [c for c in EPISODE_COLUMNS if c not in ("layout", "movers")]  # episodes.csv before them
    with open(tmp_path / "episodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=old)
        w.writeheader()
        w.writerow({c: 0 for c in old} | {"episode_id": 4, "outcome": "success", "curriculum_stage": 2})
    sb = SegmentBuilder(obs_dim=369, context_len=0)
    sb.add(make_chunk(n=4, episode_id=5, end_reason=codec.END_GOAL, end_layout=8, end_movers=6), True)
    log = TrainLog(str(tmp_path), resume_after_update=1)
    log.log_episode(sb.pop_finished()[0], update=2, wall_s=2.0)
    log.close()
    with open(tmp_path / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert all(list(r.keys()) == EPISODE_COLUMNS and None not in r.values() for r in rows)
    assert [(r["episode_id"], r["outcome"], r["curriculum_stage"]) for r in rows] == [("4", "success", "2"),
                                                                                      ("5", "success", "0")]
    assert [(r["layout"], r["movers"]) for r in rows] == [("", ""), ("8", "6")]

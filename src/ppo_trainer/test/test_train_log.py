"""Training's episodes.csv: the outcome split and the end position come from the chunk that
ends each episode."""

import csv

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.train_log import EPISODE_COLUMNS, TrainLog


def test_episodes_csv_names_each_outcome_and_end_position(tmp_path):
    sb = SegmentBuilder(obs_dim=369, context_len=0)
    ends = [(codec.END_CRASH, 3, (4.0, -1.5, 0.25)), (codec.END_OUT_OF_BOUNDS, 8, (9.5, 0.5, 5.02)),
            (codec.END_GOAL, 1, (28.4, 0.1, 1.5)), (codec.END_TIME_LIMIT, 10, (3.0, 0.0, 1.4)),
            (codec.END_PRODUCER, 0, (2.0, 0.0, 1.5))]
    for episode, (reason, outcome, position) in enumerate(ends):
        sb.add(make_chunk(n=4, episode_id=episode, sequence=episode, end_reason=reason, end_outcome=outcome,
                          end_position=position), True)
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

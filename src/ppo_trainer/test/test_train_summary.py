"""train_summary's table: success per window, split into episodes without and with movers when
episodes.csv has the movers column; a log from before that column gives the table as before."""

import csv
from typing import List

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.train_log import EPISODE_COLUMNS, TrainLog
from ppo_trainer.train_summary import summarise

# (update, movers, reached the goal) per episode; -1 movers: the producer did not know.
EPISODES = [(1, 0, True), (1, 0, False), (1, 6, True), (1, 6, False), (1, 6, False), (1, -1, True),
            (2, 0, True), (2, 0, True)]


def _write_run(run_dir) -> None:
    log = TrainLog(str(run_dir / "logs"))
    for update, step in ((1, 500), (2, 2000)):  # two windows of 1000 steps, one update in each
        log.log_update({"update": update, "training_step": step, "wall_s": 60.0 * update, "entropy": 1.5,
                        "lost": 0})
    sb = SegmentBuilder(obs_dim=369, context_len=0)
    for episode, (update, movers, goal) in enumerate(EPISODES):
        sb.add(make_chunk(n=4, episode_id=episode, sequence=episode,
                          end_reason=codec.END_GOAL if goal else codec.END_CRASH,
                          end_layout=7 if movers > 0 else 1, end_movers=movers), True)
        log.log_episode(sb.pop_finished()[0], update=update, wall_s=1.0)
    log.close()


def _table(text: str) -> List[List[str]]:
    return [[cell.strip() for cell in line.strip("|").split("|")] for line in text.splitlines()
            if line.startswith("|") and not line.startswith("|---")]


def test_success_is_split_into_episodes_without_and_with_movers(tmp_path):
    _write_run(tmp_path)
    head, first, second = _table(summarise(str(tmp_path), windows=2))
    at = {name: i for i, name in enumerate(head)}
    assert head[:5] == ["steps", "episodes", "success %", "success % no movers (episodes)",
                        "success % movers (episodes)"]
    assert [first[at[c]] for c in head[1:5]] == ["6", "50.0", "50.0 (2)", "33.3 (3)"]  # -1 in neither
    assert [second[at[c]] for c in head[1:5]] == ["2", "100.0", "100.0 (2)", "- (0)"]
    assert first[at["goal / crashed / out / time limit"]] == "3 / 3 / 0 / 0"


def test_a_log_without_the_movers_column_gives_the_table_as_before(tmp_path):
    _write_run(tmp_path)
    path = tmp_path / "logs" / "episodes.csv"
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    old = [c for c in EPISODE_COLUMNS if c not in ("layout", "movers")]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=old, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    head, first, second = _table(summarise(str(tmp_path), windows=2))
    assert head[:4] == ["steps", "episodes", "success %", "return"]
    assert len(first) == len(second) == len(head)
    assert (first[1:3], second[1:3]) == (["6", "50.0"], ["2", "100.0"])

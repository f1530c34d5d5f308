"""eval_compare pools `make eval` rows over seed directories and prints the comparison tables."""

import csv
from pathlib import Path
from typing import List, Tuple

import pytest

from ppo_trainer import eval_compare
from ppo_trainer.evaluate import CSV_COLUMNS


def write_rows(path: Path, episodes: List[Tuple[str, int]]) -> None:
    """One <set>.csv of (outcome, collisions) episodes, the other columns zero."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for j, (outcome, collisions) in enumerate(episodes):
            w.writerow({**{c: 0 for c in CSV_COLUMNS}, "episode_id": j, "outcome": outcome, "collisions": collisions})


def test_rows_of_every_seed_directory_are_pooled_per_set(tmp_path):
    write_rows(tmp_path / "a" / "seed1" / "dynamic.csv", [("success", 1), ("crashed_press", 3)])
    write_rows(tmp_path / "a" / "seed2" / "dynamic.csv", [("success", 0), ("timeout", 2), ("out_roof", 0)])
    write_rows(tmp_path / "a" / "seed1" / "static.csv", [("success", 0)])
    p = eval_compare.pool(eval_compare.read_run(str(tmp_path / "a"), "dynamic"))
    assert (p.episodes, p.successes, p.crashed, p.presses, p.out_of_bounds, p.timeouts) == (5, 2, 1, 1, 1, 1)
    assert p.contacts == pytest.approx(6 / 5) and p.contacts_in_successes == pytest.approx(0.5)

    write_rows(tmp_path / "b" / "dynamic.csv", [("crashed_tilt", 1)])
    text = eval_compare.table([("A", str(tmp_path / "a")), ("B", str(tmp_path / "b"))], ["static", "dynamic"])
    assert "| static | 1 / 1 (100.0 %), 0.00 (0.00) | - |" in text
    assert "| dynamic | 2 / 5 (40.0 %), 1.20 (0.50) | 0 / 1 (0.0 %), 1.00 (nan) |" in text
    assert "| dynamic | 1 (1) / 1 / 1 | 1 (0) / 0 / 0 |" in text


def test_bad_arguments_get_one_message_and_a_non_zero_exit(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        eval_compare.main(["no_label_here"])
    assert e.value.code == 2 and "expected LABEL=DIR" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        eval_compare.main([f"x={tmp_path / 'missing'}"])
    assert "not a directory" in capsys.readouterr().err
    assert eval_compare.main([f"x={tmp_path}"]) == 1
    assert "no <set>.csv" in capsys.readouterr().err

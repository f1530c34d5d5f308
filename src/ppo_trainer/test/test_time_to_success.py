"""time_to_success (make bench's train.time_to_90pct_minutes) from a recipe's logs: the PPO log
when it reaches the target, else the DAgger log's first student-only iteration that does, timed
at the end of its flights after the whole PPO phase."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import time_to_success

SCRIPT = Path(time_to_success.__file__)


def write_ppo(path: Path, successes: list, step_s: float = 6.0) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["wall_s", "success"])
        w.writeheader()
        for i, s in enumerate(successes):
            w.writerow({"wall_s": step_s * (i + 1), "success": int(s)})


def write_dagger(path: Path, rows: list) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["iteration", "share", "success_static", "collect_s", "clone_s"])
        w.writeheader()
        for i, (share, static, collect, clone) in enumerate(rows):
            w.writerow({"iteration": i, "share": share, "success_static": static, "collect_s": collect,
                        "clone_s": clone})


def bench_value(*args: str):
    out = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, check=True).stdout
    lines = [json.loads(x[len("BENCH "):]) for x in out.splitlines() if x.startswith("BENCH ")]
    return (lines[0]["value"] if lines else None), out


def test_ppo_log_that_reaches_the_target_is_timed_at_that_episode(tmp_path):
    write_ppo(tmp_path / "episodes.csv", [0] * 50 + [1] * 100)
    assert time_to_success.minutes_to(str(tmp_path / "episodes.csv"), 0.9, 100) == (140 * 6.0 / 60.0, 140)


def test_dagger_log_continues_a_ppo_phase_below_the_target(tmp_path):
    write_ppo(tmp_path / "episodes.csv", [0, 1] * 100)  # 50 %, 20 min of PPO
    # the oracle's iterations (share > 0) fly well but do not count; iteration 3 is the first
    write_dagger(tmp_path / "dagger.csv", [(1.0, 0.97, 60, 30), (0.5, 0.99, 60, 60), (0.0, 0.85, 60, 90),
                                           (0.0, 0.93, 120, 120), (0.0, 0.99, 60, 60)])
    value, out = bench_value(str(tmp_path / "episodes.csv"), "--dagger", str(tmp_path / "dagger.csv"))
    assert "never reached 90 %" in out and "iteration 3" in out
    assert value == round(20.0 + (90 + 120 + 150 + 120) / 60.0, 1)


def test_a_run_that_never_gets_there_prints_no_figure(tmp_path):
    write_ppo(tmp_path / "episodes.csv", [0] * 200)
    write_dagger(tmp_path / "dagger.csv", [(1.0, 0.97, 60, 30), (0.0, 0.5, 60, 60)])
    value, out = bench_value(str(tmp_path / "episodes.csv"), "--dagger", str(tmp_path / "dagger.csv"))
    assert value is None and "never reached 90 % on the static layouts either" in out

"""`make eval` / ppo_trainer.evaluate: the worker's per-episode CSV against its own statistics,
the planned episodes, the chunks a publishing worker sends, bad input, and the bootstrap
summary of a known CSV. Weight files are exported fresh (random init: its flights crash in
several ways, so the outcome split has more than one entry)."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Dict, List, Tuple

import numpy as np
import pytest
from scipy import stats as scipy_stats

from ppo_trainer import evaluate as ev
from ppo_trainer import lcm_codec as codec
from ppo_trainer.intake import LcmIntake

URL = os.environ.get("UAVNAV_LCM_URL", codec.DEFAULT_URL)
REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def weights(tmp_path_factory) -> str:
    path = tmp_path_factory.mktemp("w") / "dual_random.uavw"
    subprocess.run([sys.executable, "-m", "ppo_trainer.export", "--variant", "dual", "--init", "random",
                    "--seed", "2", "--out", str(path)], check=True, capture_output=True)
    return str(path)


def worker_run(weights: str, eval_set: ev.EvalSet, episodes: int, seed: int, csv_path: Path,
               extra: Tuple[str, ...] = ()) -> Dict[str, object]:
    """The worker as docs/evaluation.md runs it by hand; returns its STATS."""
    res = subprocess.run([ev.find_worker(), f"--weights={weights}", f"--episodes={episodes}",
                          "--layouts=" + ",".join(map(str, eval_set.layouts)), f"--seed={seed * ev.SEED_STRIDE}",
                          "--num_envs=1", f"--episodes_csv={csv_path}", "--print_stats", "--status_period_s=0",
                          *extra], capture_output=True, text=True, timeout=300, check=True)
    return json.loads(next(line for line in res.stdout.splitlines() if line.startswith("STATS "))[6:])


def test_eval_rows_match_the_workers_own_stats_and_fly_the_planned_episodes(weights, tmp_path):
    s = ev.EVAL_SETS["dynamic"]
    stats = worker_run(weights, s, 8, 3, tmp_path / "rows.csv", ("--deterministic",))
    rows = ev.read_episodes_csv(str(tmp_path / "rows.csv"))
    assert [(r["layout"], r["seed"]) for r in rows] == ev.episode_plan(s, 8, 3)
    assert [r["episode_id"] for r in rows] == list(range(8))
    # The C++ outcome names, in code order, are the codec's.
    assert list(stats["outcomes"]) == list(codec.OUTCOME_NAMES[1:])
    outcome = [str(r["outcome"]) for r in rows]
    assert stats["finished"] == stats["episodes"] == 8
    assert stats["goals"] == outcome.count("success")
    assert stats["crashes"] == sum(o.startswith("crashed_") for o in outcome)
    assert stats["out_of_bounds"] == sum(o.startswith("out_") for o in outcome)
    assert stats["time_limits"] == outcome.count("timeout")
    assert stats["outcomes"] == {o: outcome.count(o) for o in codec.OUTCOME_NAMES[1:]}
    # The episodes differ (length, end point), so the row-by-row checks are not of one copy.
    assert len({(r["steps"], r["end_x"]) for r in rows}) >= 2, outcome
    assert stats["collisions"] == sum(int(r["collisions"]) for r in rows)
    assert stats["mean_return"] == pytest.approx(np.mean([r["return"] for r in rows]), abs=1e-3)
    assert stats["published"] == 0
    for r in rows:
        terms = sum(float(r[k]) for k in ("reward_goal", "reward_collision", "reward_stability",
                                          "reward_smoothness", "reward_progress"))
        assert float(r["return"]) == pytest.approx(terms, abs=1e-5)
        assert math.isnan(float(r["path_efficiency"])) == (r["outcome"] != "success")
        assert float(r["path_length_m"]) > 0.0 and float(r["smoothness_per_m"]) >= 0.0
        assert 0.0 <= float(r["closest_goal_m"]) <= float(r["start_goal_m"]) + 1e-6
        # The episode's goal: the corridor's goal x and height, y jittered within +-1 m.
        assert (float(r["goal_x"]), float(r["goal_z"])) == pytest.approx((28.5, 1.5))
        assert abs(float(r["goal_y"])) <= 1.0
        # A crash or exit costs the crash penalty once, and a floor touch is no collision event.
        if r["outcome"] != "timeout":
            assert float(r["reward_goal"]) == -200.0
        if r["outcome"] == "crashed_floor":
            assert float(r["end_z"]) < 0.35
    # evaluate.py flies the same episodes: its CSV holds the worker's rows, text for text, in
    # episode order.
    out = tmp_path / "eval"
    assert ev.main(["--weights", weights, "--set", "dynamic", "--episodes", "8", "--seed", "3",
                    "--out", str(out)]) == 0
    mine = (tmp_path / "rows.csv").read_text().splitlines()
    assert (out / "dynamic.csv").read_text().splitlines() == [mine[0]] + sorted(
        mine[1:], key=lambda line: int(line.split(",")[0]))
    summary = (out / "summary.md").read_text()
    assert "### dynamic" in summary and "| success rate (%) |" in summary
    assert sorted(p.name for p in out.iterdir()) == ["dynamic.csv", "summary.md"]


def test_a_deterministic_worker_publishes_nothing_and_a_sampling_one_sends_each_rows_end(weights, tmp_path):
    key_file = tmp_path / "key"
    key_file.write_text(os.urandom(32).hex())
    key = codec.read_key_file(str(key_file))
    prefix = f"EVAL{os.getpid()}_{time.monotonic_ns() % 10**9}_"
    s = ev.EVAL_SETS["static"]
    common = (f"--key_file={key_file}", f"--channel_prefix={prefix}", f"--lcm_url={URL}", "--session_id=5")
    # A fixed-weights worker sends where no trainer listens (codec.fixed_rollout_channel).
    with LcmIntake(URL, key, codec.fixed_rollout_channel(prefix), 5) as intake:
        worker_run(weights, s, 4, 1, tmp_path / "det.csv", ("--deterministic",) + common)
        time.sleep(0.5)
        assert intake.queued() == 0
        stats = worker_run(weights, s, 4, 1, tmp_path / "sampled.csv", common)
        deadline = time.monotonic() + 10
        chunks: List[codec.Chunk] = []
        while time.monotonic() < deadline and len(chunks) < stats["published"]:
            chunks += [c for c, _ in intake.drain(current_version=0)]
            time.sleep(0.05)
        k = intake.counters()
    assert k.unattributed.decode_failures == 0 and k.unattributed.bad_tag == 0
    assert len(chunks) == stats["published"] > 0
    ends = {c.episode_id: c for c in chunks if c.ends_episode}
    rows = ev.read_episodes_csv(str(tmp_path / "sampled.csv"))
    assert sorted(ends) == [r["episode_id"] for r in rows] == [0, 1, 2, 3]
    for r in rows:
        c = ends[int(r["episode_id"])]
        assert c.outcome == r["outcome"]
        assert c.end_position == pytest.approx((r["end_x"], r["end_y"], r["end_z"]), abs=1e-6)
        assert c.end_step == r["steps"]


def test_bad_input_gives_one_message_a_nonzero_exit_and_overwrites_nothing(weights, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "static.csv").write_text("earlier results\n")
    with pytest.raises(SystemExit) as e:
        ev.main(["--set", "static"])  # no --weights
    assert e.value.code == 2 and "--weights" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        ev.main(["--weights", weights, "--set", "bogus"])
    assert e.value.code == 2 and "invalid choice: 'bogus'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        ev.main(["--weights", weights, "--seed", "0"])
    assert e.value.code == 2 and "--seed must be >= 1" in capsys.readouterr().err
    assert ev.main(["--weights", str(tmp_path / "missing.uavw"), "--set", "static", "--out", str(out)]) == 1
    assert "cannot read weight file" in capsys.readouterr().err
    foreign = tmp_path / "notes.uavw"
    foreign.write_text("not a weight file\n" * 10)
    assert ev.main(["--weights", str(foreign), "--set", "static", "--episodes", "2", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("evaluate: rollout_worker: ") and "notes.uavw" in err[0], err
    assert (out / "static.csv").read_text() == "earlier results\n"
    assert sorted(p.name for p in out.iterdir()) == ["static.csv"]


def test_make_eval_without_weights_says_so_before_building():
    res = subprocess.run(["make", "-s", "-C", str(REPO), "eval"], capture_output=True, text=True, timeout=60)
    assert res.returncode != 0
    assert "WEIGHTS=FILE" in res.stderr and "catkin" not in res.stdout + res.stderr


KNOWN = [  # outcome, steps, collisions, path_efficiency, smoothness
    ("success", 200, 0, 0.90, 10.0), ("success", 220, 1, 0.80, 14.0), ("success", 180, 0, 0.95, 8.0),
    ("crashed_press", 90, 2, None, 30.0), ("crashed_floor", 40, 0, None, 5.0), ("out_roof", 60, 0, None, 50.0),
    ("out_roof", 70, 1, None, 45.0), ("timeout", 600, 3, None, 100.0),
]


def write_known_csv(path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(ev.CSV_COLUMNS)
        for j, (outcome, steps, coll, eff, smooth) in enumerate(KNOWN):
            w.writerow([j, j % 6, 1000000 + j, outcome, 1.0, 0.0, 1.5, steps, -10.0 * j, -200.0, 0.0, 0.0, 0.0,
                        190.0 - 10.0 * j, coll, 27.0, 30.0, "" if eff is None else eff, smooth,
                        0.2 if outcome == "success" else 0.5 + j, 28.5, 0.0, 1.5])


def test_bootstrap_summary_of_a_known_csv(tmp_path):
    write_known_csv(tmp_path / "known.csv")
    rows = ev.read_episodes_csv(str(tmp_path / "known.csv"))
    summary = ev.summarise(rows)
    m = dict(summary.metrics)
    assert m["success rate (%)"].mean == pytest.approx(37.5)
    assert m["collisions / episode"].mean == pytest.approx(7 / 8)
    assert m["episode length (steps)"].mean == pytest.approx(1460 / 8)
    assert m["closest approach to the goal, m (failures)"].mean == pytest.approx((3.5 + 4.5 + 5.5 + 6.5 + 7.5) / 5)
    assert m["path efficiency (successes)"].mean == pytest.approx((0.90 + 0.80 + 0.95) / 3)
    assert m["path efficiency (successes)"].n == 3
    assert m["smoothness, 1/m (successes)"].mean == pytest.approx(32 / 3)
    assert m["smoothness, 1/m (all episodes)"].mean == pytest.approx(262 / 8)
    # The interval is scipy's percentile bootstrap with the module's seed, and holds the mean.
    ref = scipy_stats.bootstrap((np.array([0, 1, 0, 2, 0, 0, 1, 3], float),), np.mean, confidence_level=0.95,
                                n_resamples=ev.BOOTSTRAP_RESAMPLES, method="percentile",
                                random_state=np.random.default_rng(ev.BOOTSTRAP_SEED)).confidence_interval
    c = m["collisions / episode"]
    assert (c.low, c.high) == (ref.low, ref.high)
    assert c.low < c.mean < c.high
    assert ev.summarise(rows).metrics == summary.metrics  # seeded: the same CSV, the same intervals
    split = {label: (n, e.mean) for label, n, e in summary.outcomes}
    assert split == {"success": (3, 37.5), "crashed": (2, 25.0), "- crashed_floor": (1, 12.5),
                     "- crashed_press": (1, 12.5), "out of bounds": (2, 25.0), "- out_roof": (2, 25.0),
                     "timeout": (1, 12.5)}
    text = ev.markdown(ev.EVAL_SETS["static"], summary, 8, 1, "w.uavw")
    assert "| success rate (%) | 37.50 | [" in text
    assert "| - out_roof | 2 | 25.0 | [" in text


def test_bootstrap_of_equal_or_too_few_values():
    assert ev.bootstrap_mean([]).n == 0 and math.isnan(ev.bootstrap_mean([]).mean)
    one = ev.bootstrap_mean([4.0])
    assert one.mean == 4.0 and math.isnan(one.low)
    same = ev.bootstrap_mean([0.0] * 10)
    assert (same.mean, same.low, same.high) == (0.0, 0.0, 0.0)


def test_unseen_sets_are_fifty_layouts_each_static_even_and_dynamic_odd():
    unseen, dyn = ev.EVAL_SETS["unseen"].layouts, ev.EVAL_SETS["unseen-dynamic"].layouts
    assert len(unseen) == len(dyn) == 50
    assert all(i % 2 == 0 and 100 <= i <= 198 for i in unseen)
    assert all(i % 2 == 1 and 101 <= i <= 199 for i in dyn)
    assert ev.episode_plan(ev.EVAL_SETS["static"], 8, 2)[7] == (1, 2_000_007)

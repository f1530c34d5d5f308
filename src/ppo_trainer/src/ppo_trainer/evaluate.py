"""Evaluation of a weight file (DESIGN 7, docs/evaluation.md): the deterministic policy (mean
action) flies a fixed list of episodes per layout set in the C++ rollout worker (the fast
path), which writes one CSV row per episode; this module checks the rows against the worker's
own statistics and prints a markdown summary with 95 % bootstrap confidence intervals.

    python -m ppo_trainer.evaluate --weights FILE [--set static|unseen|dynamic|unseen-dynamic|all]
        [--episodes 50] [--seed 1] [--out DIR] [--ros]

Episode j of a set flies layout layouts[j % len(layouts)] with simulator seed
seed * 1,000,000 + j, so two weight files evaluated with the same --set/--episodes/--seed fly
the same episodes. Output: DIR/<set>.csv per set and DIR/summary.md (also printed). Nothing in
DIR is replaced unless every set was flown. --ros flies the same episodes through uav_sim_node
and policy_node (launch/eval.launch, ppo_eval_node) instead of the worker.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np
from scipy import stats as scipy_stats

from ppo_trainer.lcm_codec import OUTCOME_NAMES
from ppo_trainer.master_port import master_port

SEED_STRIDE = 1_000_000  # simulator seed of episode j: seed * SEED_STRIDE + j
# launch/ is the repository's top level (no package): src/ppo_trainer/src/ppo_trainer/ -> repo.
EVAL_LAUNCH = str(Path(__file__).resolve().parents[4] / "launch" / "eval.launch")
CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 10_000
BOOTSTRAP_SEED = 0  # the resampling itself is seeded: the same CSV gives the same intervals


@dataclass(frozen=True)
class EvalSet:
    name: str
    layouts: Tuple[int, ...]
    description: str


# uav_sim layout ids (docs/simulator.md): 0-5 static training layouts, 6-11 the same with
# movers, >= 100 the unseen generator whose odd ids have movers.
EVAL_SETS: Dict[str, EvalSet] = {s.name: s for s in (
    EvalSet("static", tuple(range(0, 6)), "the six static training layouts 0-5"),
    EvalSet("unseen", tuple(range(100, 200, 2)), "50 unseen static layouts, even ids 100-198"),
    EvalSet("dynamic", tuple(range(6, 12)), "the training layouts with moving obstacles, 6-11"),
    EvalSet("unseen-dynamic", tuple(range(101, 200, 2)), "50 unseen layouts with moving obstacles, odd ids 101-199"),
)}
SET_CHOICES = tuple(EVAL_SETS) + ("all",)

# The per-episode CSV of the rollout worker (src/rollout_worker/src/episodes_csv.cpp).
CSV_COLUMNS = ("episode_id", "layout", "seed", "outcome", "end_x", "end_y", "end_z", "steps", "return",
               "reward_goal", "reward_collision", "reward_stability", "reward_smoothness", "reward_progress",
               "collisions", "start_goal_m", "path_length_m", "path_efficiency", "smoothness_per_m",
               "closest_goal_m", "goal_x", "goal_y", "goal_z")
INT_COLUMNS = ("episode_id", "layout", "seed", "steps", "collisions")
FLOAT_COLUMNS = tuple(c for c in CSV_COLUMNS if c not in INT_COLUMNS and c != "outcome")
OUTCOMES = OUTCOME_NAMES[1:]  # "none" never ends an episode
CRASHES = tuple(o for o in OUTCOMES if o.startswith("crashed_"))
OUTS = tuple(o for o in OUTCOMES if o.startswith("out_"))

Row = Dict[str, object]


class EvaluationError(RuntimeError):
    """Bad input or a failed run: the message is printed as is and evaluation exits non-zero."""


def episode_plan(eval_set: EvalSet, episodes: int, seed: int) -> List[Tuple[int, int]]:
    """(layout, simulator seed) of each episode index, the rule the worker applies to
    --layouts, --episodes and --seed."""
    return [(eval_set.layouts[j % len(eval_set.layouts)], seed * SEED_STRIDE + j) for j in range(episodes)]


def find_worker() -> str:
    """The built rollout_worker: $ROLLOUT_WORKER, else lib/rollout_worker/rollout_worker in a
    devel space on CMAKE_PREFIX_PATH (scripts/env.sh sources catkin_ws/devel)."""
    if os.environ.get("ROLLOUT_WORKER"):
        return os.environ["ROLLOUT_WORKER"]
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep):
        candidate = os.path.join(prefix, "lib", "rollout_worker", "rollout_worker")
        if prefix and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    raise EvaluationError("rollout_worker not found in any devel space on CMAKE_PREFIX_PATH: "
                          "run `make build` and `source scripts/env.sh`")


# ----- per-episode rows -----
def read_episodes_csv(path: str) -> List[Row]:
    """The worker's rows with typed values (path_efficiency NaN where empty), in episode order."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != CSV_COLUMNS:
            raise EvaluationError(f"{path}: columns {reader.fieldnames}, expected {list(CSV_COLUMNS)}")
        rows: List[Row] = []
        for r in reader:
            row: Row = {"outcome": r["outcome"]}
            row.update({k: int(r[k]) for k in INT_COLUMNS})
            row.update({k: float(r[k]) if r[k] != "" else math.nan for k in FLOAT_COLUMNS})
            rows.append(row)
    return sorted(rows, key=lambda r: int(r["episode_id"]))


def sort_episodes_csv(path: str) -> None:
    """Puts the worker's rows (written as episodes end) in episode order, text unchanged."""
    with open(path) as f:
        header, *lines = f.read().splitlines()
    lines.sort(key=lambda line: int(line.split(",", 1)[0]))
    with open(path, "w") as f:
        f.write("\n".join([header] + lines) + "\n")


def check_plan(rows: List[Row], plan: List[Tuple[int, int]]) -> None:
    """Every planned episode exactly once, in order."""
    flown = [(int(r["episode_id"]), int(r["layout"]), int(r["seed"])) for r in rows]
    expected = [(j, layout, seed) for j, (layout, seed) in enumerate(plan)]
    if flown != expected:
        raise EvaluationError(f"{len(rows)} episodes were flown that are not the {len(plan)} planned ones")


def check_stats(rows: List[Row], worker_stats: Dict[str, object]) -> None:
    """The rows add up to the worker's own counts."""
    counts = {o: sum(r["outcome"] == o for r in rows) for o in OUTCOMES}
    checks = {"finished": (len(rows), worker_stats["finished"]),
              "collisions": (sum(int(r["collisions"]) for r in rows), worker_stats["collisions"]),
              "outcomes": (counts, worker_stats["outcomes"])}
    bad = {k: v for k, v in checks.items() if v[0] != v[1]}
    if bad:
        raise EvaluationError(f"episode rows disagree with the worker's statistics (rows, worker): {bad}")


def run_worker(weights: str, eval_set: EvalSet, episodes: int, seed: int, csv_path: str, envs: int,
               worker: str, config: Optional[str] = None) -> List[Row]:
    """Flies the set's episodes in one deterministic rollout_worker (it publishes nothing) and
    returns its checked rows."""
    plan = episode_plan(eval_set, episodes, seed)
    cmd = [worker, f"--weights={weights}", "--deterministic", f"--episodes={episodes}",
           "--layouts=" + ",".join(str(x) for x in eval_set.layouts), f"--seed={seed * SEED_STRIDE}",
           f"--num_envs={max(1, min(envs, episodes))}", f"--episodes_csv={csv_path}", "--print_stats",
           "--status_period_s=0"]
    if config:
        cmd.insert(1, f"--config={config}")
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        why = [line for line in res.stderr.splitlines() if line.startswith("rollout_worker:")]
        raise EvaluationError(why[-1] if why else f"rollout_worker exited {res.returncode}: {res.stderr.strip()}")
    stats_lines = [line for line in res.stdout.splitlines() if line.startswith("STATS ")]
    if not stats_lines:
        raise EvaluationError("rollout_worker printed no STATS line")
    sort_episodes_csv(csv_path)
    rows = read_episodes_csv(csv_path)
    check_plan(rows, plan)
    check_stats(rows, json.loads(stats_lines[-1][len("STATS "):]))
    return rows


def run_ros(weights: str, eval_set: EvalSet, episodes: int, seed: int, csv_path: str) -> List[Row]:
    """Flies the set's episodes through uav_sim_node (lockstep) and policy_node (deterministic)
    with launch/eval.launch on a ROS master of its own (a free port outside the ephemeral range: no other experiment's
    topics), and returns the checked rows; path metrics are empty on this path."""
    port = master_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}")
    cmd = ["roslaunch", "-p", str(port), EVAL_LAUNCH, f"weights:={weights}", f"csv:={csv_path}",
           f"set:={eval_set.name}", f"episodes:={episodes}", f"seed:={seed}"]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if not os.path.exists(csv_path):
        out = (res.stdout + res.stderr).splitlines()
        why = [line for line in out if "ppo_eval:" in line or ("policy_node:" in line and "refus" in line)]
        raise EvaluationError(f"the ROS evaluation wrote no rows (roslaunch exit {res.returncode}): "
                              + (why[-1].strip() if why else "\n".join(out[-5:])))
    rows = read_episodes_csv(csv_path)
    check_plan(rows, episode_plan(eval_set, episodes, seed))
    return rows


# ----- summary -----
@dataclass
class Estimate:
    mean: float  # NaN without values
    low: float   # the 95 % bootstrap interval; NaN with fewer than two values
    high: float
    n: int


def bootstrap_mean(values: Sequence[float]) -> Estimate:
    """Mean with a 95 % percentile bootstrap interval (scipy.stats.bootstrap, seeded). The
    percentile method stays defined when every value is equal (all successes, no collisions),
    where BCa is not."""
    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    if x.size < 2:
        return Estimate(float(x[0]), math.nan, math.nan, 1)
    if np.all(x == x[0]):
        return Estimate(float(x[0]), float(x[0]), float(x[0]), int(x.size))
    res = scipy_stats.bootstrap((x,), np.mean, confidence_level=CONFIDENCE, n_resamples=BOOTSTRAP_RESAMPLES,
                                method="percentile", random_state=np.random.default_rng(BOOTSTRAP_SEED))
    return Estimate(float(x.mean()), float(res.confidence_interval.low), float(res.confidence_interval.high),
                    int(x.size))


@dataclass
class SetSummary:
    episodes: int
    metrics: List[Tuple[str, Estimate]]   # (label, estimate) in table order
    outcomes: List[Tuple[str, int, Estimate]]  # (outcome or group, episodes, share estimate)


def summarise(rows: List[Row]) -> SetSummary:
    success = [r["outcome"] == "success" for r in rows]
    wins = [r for r, s in zip(rows, success) if s]
    metrics = [
        ("success rate (%)", bootstrap_mean([100.0 * s for s in success])),
        ("collisions / episode", bootstrap_mean([float(r["collisions"]) for r in rows])),
        ("episode length (steps)", bootstrap_mean([float(r["steps"]) for r in rows])),
        ("path efficiency (successes)", bootstrap_mean([float(r["path_efficiency"]) for r in wins])),
        ("smoothness, 1/m (successes)", bootstrap_mean([float(r["smoothness_per_m"]) for r in wins])),
        ("smoothness, 1/m (all episodes)", bootstrap_mean([float(r["smoothness_per_m"]) for r in rows])),
        ("return", bootstrap_mean([float(r["return"]) for r in rows])),
        ("closest approach to the goal, m (failures)",
         bootstrap_mean([float(r["closest_goal_m"]) for r, s in zip(rows, success) if not s])),
    ]

    def share(match: Callable[[str], bool]) -> Tuple[int, Estimate]:
        hits = [match(str(r["outcome"])) for r in rows]
        return sum(hits), bootstrap_mean([100.0 * h for h in hits])

    groups = [("success", ("success",)), ("crashed", CRASHES), ("out of bounds", OUTS), ("timeout", ("timeout",))]
    outcomes = []
    for label, members in groups:
        n, est = share(lambda o, m=members: o in m)
        outcomes.append((label, n, est))
        if len(members) > 1:
            for m in members:
                n_m, est_m = share(lambda o, m=m: o == m)
                if n_m:
                    outcomes.append((f"- {m}", n_m, est_m))
    return SetSummary(len(rows), metrics, outcomes)


def _fmt(x: float, digits: int) -> str:
    return "n/a" if math.isnan(x) else f"{x:.{digits}f}"


def _interval(e: Estimate, digits: int) -> str:
    return "n/a" if math.isnan(e.low) else f"[{_fmt(e.low, digits)}, {_fmt(e.high, digits)}]"


def markdown(eval_set: EvalSet, summary: SetSummary, episodes: int, seed: int, weights: str,
             ros: bool = False) -> str:
    first, last = seed * SEED_STRIDE, seed * SEED_STRIDE + episodes - 1
    path = "uav_sim_node + policy_node (ROS, lockstep)" if ros else "rollout_worker (fast path)"
    lines = [f"### {eval_set.name}: {eval_set.description}",
             f"{summary.episodes} episodes, simulator seeds {first}-{last}, weights `{weights}`, "
             f"deterministic policy, {path}; 95 % percentile bootstrap intervals ({BOOTSTRAP_RESAMPLES} resamples)",
             "", "| metric | mean | 95 % CI | n |", "|---|---|---|---|"]
    for label, e in summary.metrics:
        digits = 3 if "efficiency" in label else 2
        lines.append(f"| {label} | {_fmt(e.mean, digits)} | {_interval(e, digits)} | {e.n} |")
    lines += ["", "| outcome | episodes | share (%) | 95 % CI |", "|---|---|---|---|"]
    for label, n, e in summary.outcomes:
        lines.append(f"| {label} | {n} | {_fmt(e.mean, 1)} | {_interval(e, 1)} |")
    return "\n".join(lines) + "\n"


# ----- command line -----
def parse_args(argv: Optional[List[str]]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python -m ppo_trainer.evaluate", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", required=True, help="weight file (.uavw)")
    ap.add_argument("--set", default="all", choices=SET_CHOICES, help="layout set (default all: each in turn)")
    ap.add_argument("--episodes", type=int, default=50, help="episodes per set (default 50)")
    ap.add_argument("--seed", type=int, default=1, help="episode seed: simulator seeds seed*1e6 + j (default 1)")
    ap.add_argument("--out", default=None, help="output directory (default runs/eval/<weights name>_seed<seed>)")
    ap.add_argument("--envs", type=int, default=1,
                    help="environments the worker steps together (default 1: the policy node's one-stream "
                         "arithmetic; more are faster, but batched products round differently per column)")
    ap.add_argument("--config", default=None, help="rollout_worker YAML (default: the simulator's defaults)")
    ap.add_argument("--ros", action="store_true",
                    help="fly through uav_sim_node (lockstep) and policy_node instead (launch/eval.launch; "
                         "no path metrics)")
    args = ap.parse_args(argv)
    if args.episodes < 1:
        ap.error("--episodes must be >= 1")
    if not 1 <= args.seed < 2 ** 63 // SEED_STRIDE:
        ap.error("--seed must be >= 1")
    if args.envs < 1:
        ap.error("--envs must be >= 1")
    return args


def evaluate(args: argparse.Namespace) -> str:
    """Runs every requested set; returns the markdown summary. Raises EvaluationError."""
    weights = os.path.abspath(args.weights)
    if not os.path.isfile(weights) or not os.access(weights, os.R_OK):
        raise EvaluationError(f"cannot read weight file {args.weights}")
    worker = None if args.ros else find_worker()
    names = list(EVAL_SETS) if args.set == "all" else [args.set]
    out = args.out or os.path.join("runs", "eval", f"{os.path.splitext(os.path.basename(weights))[0]}_seed{args.seed}")
    os.makedirs(out, exist_ok=True)
    tmp = {name: os.path.join(out, f".{name}.csv.{os.getpid()}.tmp") for name in names}
    parts = []
    try:
        for name in names:
            s = EVAL_SETS[name]
            if worker is None:
                rows = run_ros(weights, s, args.episodes, args.seed, tmp[name])
            else:
                rows = run_worker(weights, s, args.episodes, args.seed, tmp[name], args.envs, worker, args.config)
            parts.append(markdown(s, summarise(rows), args.episodes, args.seed, args.weights, args.ros))
        text = "\n".join(parts)
        summary_tmp = os.path.join(out, f".summary.md.{os.getpid()}.tmp")
        with open(summary_tmp, "w") as f:
            f.write(text)
        # Every set was flown: only now are earlier results replaced.
        for name in names:
            os.replace(tmp[name], os.path.join(out, f"{name}.csv"))
        os.replace(summary_tmp, os.path.join(out, "summary.md"))
    finally:
        for path in list(tmp.values()) + [os.path.join(out, f".summary.md.{os.getpid()}.tmp")]:
            if os.path.exists(path):
                os.remove(path)
    return text + f"\nrows: {', '.join(os.path.join(out, n + '.csv') for n in names)}; summary: {os.path.join(out, 'summary.md')}\n"


def main(argv: Optional[List[str]] = None) -> int:
    args = parse_args(argv)
    try:
        print(evaluate(args), end="")
    except EvaluationError as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

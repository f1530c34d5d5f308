"""Picks a run's weights by a validation evaluation (docs/training.md, Selecting the weights).

    python -m ppo_trainer.select_weights --run DIR [--set static [--set dynamic ...]] [--episodes 48] [--seed 3]

Flies every weight file the trainer kept in DIR/weights (the snapshots every `snapshot_every`
versions and the last `keep_weight_files`) deterministically on the episodes of each --set,
prints a markdown table (version, success % over all of them, median closest approach of the
failures, collisions per episode) and copies the best to DIR/weights/policy_selected.uavw: the highest success rate,
ties to the smaller median closest approach, then the newer version. The validation seed must
not be the one the result is reported on (the model cards use SEED=11), so that the choice does
not inflate the reported number.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from typing import List, Optional

import numpy as np
from tqdm import tqdm

from ppo_trainer.evaluate import EVAL_SETS, EvaluationError, find_worker, run_worker

WEIGHT_FILE = re.compile(r"policy_(\d{6})\.uavw")
SELECTED = "policy_selected.uavw"


@dataclass
class Candidate:
    version: int
    path: str
    success_pct: float = math.nan
    median_closest_m: float = math.nan  # of the failures; 0 when every episode succeeded
    collisions: float = math.nan

    def key(self) -> tuple:
        return (self.success_pct, -self.median_closest_m, self.version)


def candidates(weights_dir: str) -> List[Candidate]:
    found = []
    for name in os.listdir(weights_dir):
        m = WEIGHT_FILE.fullmatch(name)
        if m:
            found.append(Candidate(int(m.group(1)), os.path.join(weights_dir, name)))
    return sorted(found, key=lambda c: c.version)


def score(c: Candidate, set_names: List[str], episodes: int, seed: int, worker: str, envs: int) -> None:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in set_names:
            rows += run_worker(c.path, EVAL_SETS[name], episodes, seed, os.path.join(tmp, f"{name}.csv"), envs, worker)
    success = [r["outcome"] == "success" for r in rows]
    failures = [float(r["closest_goal_m"]) for r, s in zip(rows, success) if not s]
    c.success_pct = 100.0 * sum(success) / len(rows)
    c.median_closest_m = float(np.median(failures)) if failures else 0.0
    c.collisions = float(np.mean([float(r["collisions"]) for r in rows]))


def table(cands: List[Candidate], best: Candidate) -> str:
    lines = ["| version | success % | median closest, failures (m) | collisions / episode | |",
             "|---|---|---|---|---|"]
    for c in cands:
        mark = "selected" if c is best else ""
        lines.append(f"| {c.version} | {c.success_pct:.1f} | {c.median_closest_m:.2f} | {c.collisions:.2f} | {mark} |")
    return "\n".join(lines)


def parse_args(argv: Optional[List[str]]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog="python -m ppo_trainer.select_weights", description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", required=True, help="run directory (make train's RUN_DIR)")
    ap.add_argument("--set", action="append", choices=tuple(EVAL_SETS), dest="sets",
                    help="validation set, repeatable (default static)")
    ap.add_argument("--episodes", type=int, default=48, help="episodes per file (default 48)")
    ap.add_argument("--seed", type=int, default=3, help="validation episode seed (default 3; not the reported one)")
    ap.add_argument("--envs", type=int, default=8, help="environments stepped together (default 8)")
    args = ap.parse_args(argv)
    args.sets = args.sets or ["static"]
    if args.episodes < 1:
        ap.error("--episodes must be >= 1")
    if args.seed < 1:
        ap.error("--seed must be >= 1")
    return args


def select(args: argparse.Namespace) -> Candidate:
    weights_dir = os.path.join(args.run, "weights")
    if not os.path.isdir(weights_dir):
        raise EvaluationError(f"{weights_dir} does not exist: is {args.run} a run directory?")
    cands = candidates(weights_dir)
    if not cands:
        raise EvaluationError(f"no policy_NNNNNN.uavw in {weights_dir}")
    worker = find_worker()
    for c in tqdm(cands, desc="select", unit="file"):
        score(c, args.sets, args.episodes, args.seed, worker, args.envs)
    best = max(cands, key=Candidate.key)
    tmp = os.path.join(weights_dir, f".{SELECTED}.{os.getpid()}.tmp")
    shutil.copyfile(best.path, tmp)
    os.replace(tmp, os.path.join(weights_dir, SELECTED))
    print(f"### {' + '.join(args.sets)}, {args.episodes} episodes each, seed {args.seed}: "
          f"{len(cands)} files of {args.run}\n")
    print(table(cands, best))
    print(f"\nselected version {best.version} -> {os.path.join(weights_dir, SELECTED)}")
    return best


def main(argv: Optional[List[str]] = None) -> int:
    args = parse_args(argv)
    try:
        select(args)
    except EvaluationError as e:
        print(f"select_weights: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Pools `make eval` outputs over seeds and compares weight files side by side, as the tables of
docs/training.md (Table 2 among them): per layout set, successes of all pooled episodes,
collisions (contacts) per episode over all episodes and over the successful ones, and the
failures by kind.

    python -m ppo_trainer.eval_compare LABEL=DIR [LABEL=DIR ...] [--sets static dynamic ...]

Each DIR is one `make eval` output directory (DIR/<set>.csv) or a directory of them (for example
runs/eval/<name>/seed17, seed11, ...): every <set>.csv under DIR is read and pooled. Two runs
compare fairly only on the same episodes (the same --episodes and --seed lists); the table
prints each run's episode count so a mismatch shows.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

from ppo_trainer.evaluate import CRASHES, EVAL_SETS, OUTS, EvaluationError, Row, read_episodes_csv


@dataclass(frozen=True)
class Pooled:
    episodes: int
    successes: int
    contacts: float  # per episode, all episodes
    contacts_in_successes: float  # per successful episode (NaN without one)
    crashed: int
    presses: int  # of the crashes: pressed by a mover into a wall or the floor
    out_of_bounds: int
    timeouts: int


def pool(rows: Sequence[Row]) -> Pooled:
    wins = [r for r in rows if r["outcome"] == "success"]
    outcomes = [str(r["outcome"]) for r in rows]
    return Pooled(
        episodes=len(rows),
        successes=len(wins),
        contacts=sum(int(r["collisions"]) for r in rows) / len(rows) if rows else float("nan"),
        contacts_in_successes=sum(int(r["collisions"]) for r in wins) / len(wins) if wins else float("nan"),
        crashed=sum(o in CRASHES for o in outcomes),
        presses=outcomes.count("crashed_press"),
        out_of_bounds=sum(o in OUTS for o in outcomes),
        timeouts=outcomes.count("timeout"),
    )


def read_run(directory: str, set_name: str) -> List[Row]:
    """Every <set_name>.csv under directory (itself included), pooled in path order."""
    files = sorted(Path(directory).rglob(f"{set_name}.csv"))
    rows: List[Row] = []
    for f in files:
        rows += read_episodes_csv(str(f))
    return rows


def table(runs: Sequence[Tuple[str, str]], sets: Sequence[str]) -> str:
    """Two markdown tables: successes and contacts, then failures by kind, one column per run."""
    pooled: Dict[Tuple[str, str], Pooled] = {}
    for label, directory in runs:
        for s in sets:
            rows = read_run(directory, s)
            if rows:
                pooled[(label, s)] = pool(rows)
    if not pooled:
        raise EvaluationError(f"no <set>.csv of {list(sets)} under {[d for _, d in runs]}")
    header = "| set | " + " | ".join(label for label, _ in runs) + " |"
    rule = "|---" * (len(runs) + 1) + "|"
    succ = ["successes of episodes (%), contacts / episode (in successes)", "", header, rule]
    fail = ["", "failures: crashed (of them pressed by a mover) / out of bounds / time limit", "", header, rule]
    for s in sets:
        a, b = [], []
        for label, _ in runs:
            p = pooled.get((label, s))
            if p is None:
                a.append("-")
                b.append("-")
                continue
            a.append(f"{p.successes} / {p.episodes} ({100.0 * p.successes / p.episodes:.1f} %), "
                     f"{p.contacts:.2f} ({p.contacts_in_successes:.2f})")
            b.append(f"{p.crashed} ({p.presses}) / {p.out_of_bounds} / {p.timeouts}")
        succ.append(f"| {s} | " + " | ".join(a) + " |")
        fail.append(f"| {s} | " + " | ".join(b) + " |")
    return "\n".join(succ + fail) + "\n"


def parse_run(text: str) -> Tuple[str, str]:
    label, sep, directory = text.partition("=")
    if not sep or not label or not directory:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LABEL=DIR")
    if not Path(directory).is_dir():
        raise argparse.ArgumentTypeError(f"{directory}: not a directory")
    return label, directory


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ppo_trainer.eval_compare", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=parse_run, metavar="LABEL=DIR", help="a run's eval output(s)")
    ap.add_argument("--sets", nargs="+", default=list(EVAL_SETS), choices=list(EVAL_SETS),
                    help="layout sets, in row order (default: all four)")
    args = ap.parse_args(argv)
    try:
        sys.stdout.write(table(args.runs, args.sets))
    except EvaluationError as e:
        print(f"eval_compare: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

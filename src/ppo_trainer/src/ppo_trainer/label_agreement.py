"""Where a DAgger student departs from its labels (docs/training.md, "Contacts with movers").

    python -m ppo_trainer.label_agreement runs/<run>/dagger/demos_13_*.bin [--window 20] [--strong 0.5]

Reads demonstration files of student flights (steps the oracle did not fly, in episodes with
movers) and prints one markdown row each for the steps within `window` steps up to a contact
onset, the other steps and all: how often the label's lateral command is strong (|vy| above
`strong`, in action units) and, of those steps, how often the student flew the other side,
about nothing (|vy| <= 0.1) or the same side; and the mean vx of label and flight."""

from __future__ import annotations

import argparse
import sys
from typing import Dict, List, Optional

import numpy as np

from ppo_trainer.demos import FLAG_COLLIDED, FLAG_EXPERT, DemoFileError, read_demos

FLOWN_ZERO = 0.1  # |vy| at or below this counts as flying neither side


def near_contact(records: np.ndarray, window: int) -> np.ndarray:
    """True for the steps at most window - 1 steps before a contact onset of the same episode
    (the onset's step included)."""
    order = np.lexsort((records["step"], records["episode_id"]))
    r = records[order]
    near_sorted = np.zeros(len(r), bool)
    onsets = np.flatnonzero((r["flags"] & FLAG_COLLIDED) != 0)
    for i in onsets:
        lo = i
        while lo > 0 and i - lo + 1 < window and r["episode_id"][lo - 1] == r["episode_id"][i]:
            lo -= 1
        near_sorted[lo:i + 1] = True
    near = np.zeros(len(r), bool)
    near[order] = near_sorted
    return near


def agreement(files: List[np.ndarray], window: int = 20, strong: float = 0.5) -> Dict[str, Dict[str, float]]:
    """Per group (near contact, far, all) of the student-flown mover steps of the files' records
    (one array per file: episode ids are a file's own): step count, the share of strong lateral
    labels, and of those the shares flown opposite, about zero and same side."""
    kept = [r[(r["movers"] > 0) & ((r["flags"] & FLAG_EXPERT) == 0)] for r in files]
    flown = np.concatenate(kept)
    near = np.concatenate([near_contact(r, window) for r in kept])
    out: Dict[str, Dict[str, float]] = {}
    for name, m in (("near contact", near), ("far from contacts", ~near), ("all", np.ones(len(flown), bool))):
        e, t = flown["expert_u"][m], flown["taken_u"][m]
        hard = np.abs(e[:, 1]) > strong
        n_hard = max(int(hard.sum()), 1)
        moved = np.abs(t[:, 1]) > FLOWN_ZERO
        same = np.sign(t[:, 1]) == np.sign(e[:, 1])
        out[name] = {"steps": int(m.sum()), "strong": float(hard.mean()) if m.any() else float("nan"),
                     "opposite": float((hard & moved & ~same).sum() / n_hard),
                     "zero": float((hard & ~moved).sum() / n_hard),
                     "same": float((hard & moved & same).sum() / n_hard),
                     "label_vx": float(e[:, 0].mean()) if m.any() else float("nan"),
                     "flown_vx": float(t[:, 0].mean()) if m.any() else float("nan")}
    return out


def markdown(rows: Dict[str, Dict[str, float]], strong: float) -> str:
    lines = [f"| student steps with movers | steps | label \\|vy\\| > {strong:g} | of these flown: other side / "
             "about zero / same side | mean vx, label / flown |", "|---|---|---|---|---|"]
    for name, r in rows.items():
        lines.append(f"| {name} | {r['steps']} | {r['strong']:.2f} | {r['opposite']:.2f} / {r['zero']:.2f} / "
                     f"{r['same']:.2f} | {r['label_vx']:+.2f} / {r['flown_vx']:+.2f} |")
    return "\n".join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description="Where a DAgger student departs from its labels.")
    p.add_argument("demos", nargs="+", help="demonstration files of student flights")
    p.add_argument("--window", type=int, default=20, help="steps up to a contact onset that count as near it")
    p.add_argument("--strong", type=float, default=0.5, help="|vy| label (action units) that counts as strong")
    args = p.parse_args(argv)
    if args.window < 1 or not 0.0 <= args.strong < 1.0:
        p.error("--window must be >= 1 and --strong in [0, 1)")
    try:
        files = [read_demos(f).records for f in args.demos]
    except (OSError, DemoFileError, ValueError) as err:
        print(f"label_agreement: {err}", file=sys.stderr)
        return 1
    print(markdown(agreement(files, args.window, args.strong), args.strong))
    return 0


if __name__ == "__main__":
    sys.exit(main())

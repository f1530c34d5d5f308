#!/usr/bin/env python3
"""Learning curves of a training run, like the paper's Figs. 6-10, from the trainer's CSV logs
(ppo_trainer.train_log: logs/updates.csv, logs/episodes.csv; raw rewards).

    .venv/bin/python scripts/plot_training.py runs/<run>/logs [--out curves.png] [--window 100]

Panels over training steps: success rate and mean episode return (moving averages over the last
`window` episodes, with the per-update means behind them), collisions per episode, episode
length, policy entropy and the fusion gate's mean, value loss and explained variance.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
from dataclasses import dataclass
from typing import Dict, List, Optional

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


@dataclass
class Logs:
    updates: Dict[str, np.ndarray]
    episodes: Dict[str, np.ndarray]


def read_csv(path: str) -> Dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return {}

    def num(v: str) -> float:
        try:
            return float(v)
        except ValueError:
            return math.nan
    return {k: np.array([num(r[k]) for r in rows]) for k in rows[0]}


def load(log_dir: str) -> Logs:
    return Logs(read_csv(os.path.join(log_dir, "updates.csv")), read_csv(os.path.join(log_dir, "episodes.csv")))


def moving_average(x: np.ndarray, window: int) -> np.ndarray:
    c = np.cumsum(np.insert(x.astype(np.float64), 0, 0.0))
    n = np.minimum(np.arange(1, len(x) + 1), window)
    return (c[1:] - c[np.arange(1, len(x) + 1) - n]) / n


def episode_steps(logs: Logs) -> Optional[np.ndarray]:
    """Steps produced up to the end of each episode (cumulative episode lengths, in the order
    the trainer finished them): the x position of the episode moving averages."""
    e = logs.episodes
    if not e:
        return None
    return np.cumsum(e["length"])


def plot(logs: Logs, out: str, window: int, title: str) -> None:
    u, e = logs.updates, logs.episodes
    if not u:
        raise SystemExit("plot_training: no update rows to plot")
    x = u["training_step"] / 1e6
    fig, axes = plt.subplots(3, 2, figsize=(12, 11), sharex=True)
    ex = episode_steps(logs)

    def episodic(ax, column: str, per_update: str, label: str, scale: float = 1.0) -> None:
        ax.plot(x, u[per_update] * scale, color="0.75", lw=0.8, label="per update")
        if ex is not None and column in e:
            ax.plot(ex / 1e6, moving_average(e[column], window) * scale, lw=1.6,
                    label=f"last {window} episodes")
        ax.set_ylabel(label)
        ax.legend(loc="best", fontsize=8)

    episodic(axes[0, 0], "success", "success_rate", "success rate (%)", 100.0)
    episodic(axes[0, 1], "raw_return", "mean_return", "episode return (raw)")
    episodic(axes[1, 0], "collisions", "collisions_per_episode", "collisions per episode")
    episodic(axes[1, 1], "length", "mean_length", "episode length (steps)")
    ax = axes[2, 0]
    ax.plot(x, u["entropy"], label="policy entropy")
    ax.set_ylabel("entropy (nats)")
    if np.isfinite(u["gate_mean"]).any():
        g = ax.twinx()
        g.plot(x, u["gate_mean"], color="tab:green", label="gate mean g")
        g.set_ylabel("gate mean (LSTM share)")
        g.set_ylim(0, 1)
        g.legend(loc="upper right", fontsize=8)
    ax.legend(loc="upper left", fontsize=8)
    ax = axes[2, 1]
    ax.plot(x, u["value_loss"], label="value loss")
    ax.set_ylabel("value loss (scaled returns)")
    ev = ax.twinx()
    ev.plot(x, u["explained_variance"], color="tab:red", label="explained variance")
    ev.set_ylim(-1, 1)
    ev.set_ylabel("explained variance")
    ax.legend(loc="upper left", fontsize=8)
    ev.legend(loc="upper right", fontsize=8)
    for a in axes[-1]:
        a.set_xlabel("training steps (millions)")
    for a in axes.flat:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_training: {out} ({len(x)} updates, {len(e.get('update', []))} episodes)")


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("log_dir", help="directory with updates.csv and episodes.csv")
    p.add_argument("--out", default=None, help="PNG to write (default <log_dir>/curves.png)")
    p.add_argument("--window", type=int, default=100, help="episodes in the moving average")
    p.add_argument("--title", default=None)
    args = p.parse_args(argv)
    logs = load(args.log_dir)
    plot(logs, args.out or os.path.join(args.log_dir, "curves.png"), args.window,
         args.title or os.path.abspath(args.log_dir))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""CSV logs of training: one row per update (updates.csv) and one per finished episode
(episodes.csv), raw rewards only. Rows are flushed as written; on resume the update rows after
the checkpoint's update are dropped (they are redone), episode rows are kept (they happened).
A kill can land between the checkpoint and its row, or inside a row: on resume a torn last line
is cut from both files, an incomplete update row is dropped, and the checkpoint's own row (the
checkpoint carries it) is put back if the file lacks it, so updates.csv counts 1..N without a
hole (scripts/chaos_train.sh checks it). A log an older trainer wrote gets the current columns
(empty in its old rows). `scripts/plot_training.py` turns them into curves.
"""

from __future__ import annotations

import csv
import math
import os
from typing import Any, Dict, List, Optional

from ppo_trainer.segments import EpisodeRecord

UPDATE_COLUMNS: List[str] = [
    "update", "policy_version", "training_step", "wall_s", "batch_steps", "train_steps", "sequences",
    "minibatches", "update_s", "steps_per_s", "episodes", "success_rate", "mean_return", "mean_length",
    "collisions_per_episode", "mean_goal", "mean_collision", "mean_stability", "mean_smoothness",
    "mean_progress", "policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
    "explained_variance", "gate_mean", "grad_norm", "max_log_prob_diff", "max_value_diff",
    "curriculum_stage", "goal_radius_m", "mover_speed_mps", "stage_success_rate", "reward_std", "learning_rate", "max_lag", "producers",
    "received", "lost", "duplicates", "stale", "bad_tag", "decode_failures", "wrong_session", "overflow",
    "context_gaps", "episode_gaps", "restarts", "timeouts", "lost_by_producer", "statuses", "top_ups",
    "stall_top_ups", "short_batches", "batch_s", "check_s", "epochs_s", "export_s", "checkpoint_s",
]
EPISODE_COLUMNS: List[str] = [
    "wall_s", "update", "producer_id", "run_id", "episode_id", "policy_version", "length",
    "raw_return", "goal", "collision", "stability", "smoothness", "progress", "collisions",
    "success", "end_reason", "outcome", "end_x", "end_y", "end_z", "layout", "movers", "complete",
    "curriculum_stage",
]
TERM_NAMES = ("goal", "collision", "stability", "smoothness", "progress")


def _fmt(v: Any) -> Any:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.7g}"
    if isinstance(v, bool):
        return int(v)
    return v


def _cut_torn_tail(path: str) -> None:
    """A process killed inside a write leaves a last line without its newline: that partial row
    is cut, so the next row starts on a line of its own."""
    if not os.path.exists(path):
        return
    with open(path, "rb+") as f:
        data = f.read()
        if data and not data.endswith(b"\n"):
            f.truncate(data.rfind(b"\n") + 1)


def _rewrite(path: str, columns: List[str], rows: List[Dict[str, Any]]) -> None:
    """Replaces the file by these rows under this header (a temporary file, then a rename)."""
    tmp = path + ".tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    os.replace(tmp, path)


def _adopt_columns(path: str, columns: List[str]) -> None:
    """A log an older trainer wrote under other columns (episodes.csv before layout and movers)
    is rewritten under the current header before rows are appended: its rows keep their values,
    the columns they lack stay empty."""
    if not os.path.exists(path) or os.path.getsize(path) == 0:
        return
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames == columns:
            return
        rows = list(reader)
    _rewrite(path, columns, rows)


class _CsvFile:
    def __init__(self, path: str, columns: List[str]) -> None:
        self.columns = columns
        _cut_torn_tail(path)
        _adopt_columns(path, columns)
        new = not os.path.exists(path) or os.path.getsize(path) == 0
        self._f = open(path, "a", newline="")
        self._w = csv.DictWriter(self._f, fieldnames=columns, extrasaction="raise")
        if new:
            self._w.writeheader()
            self._f.flush()

    def write(self, row: Dict[str, Any]) -> None:
        self._w.writerow({k: _fmt(row.get(k, "")) for k in self.columns})
        self._f.flush()

    def close(self) -> None:
        self._f.close()


def _complete(row: Dict[str, Any]) -> bool:
    """csv.DictReader puts None where a short (torn) row has no field, and under None what a
    long one has too many."""
    return None not in row and all(row.get(c) is not None for c in UPDATE_COLUMNS)


def _drop_updates_after(path: str, last_update: int, last_row: Optional[Dict[str, Any]]) -> None:
    """Keeps the complete rows up to last_update; appends last_row (the checkpoint's) if the
    file has no complete row of last_update."""
    rows: List[Dict[str, Any]] = []
    if os.path.exists(path):
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    keep = [r for r in rows if _complete(r) and r["update"].isdigit() and int(r["update"]) <= last_update]
    if last_row is not None and int(last_row["update"]) == last_update and \
            not any(int(r["update"]) == last_update for r in keep):
        keep.append({k: _fmt(last_row.get(k, "")) for k in UPDATE_COLUMNS})
    _rewrite(path, UPDATE_COLUMNS, keep)


class TrainLog:
    def __init__(self, directory: str, resume_after_update: Optional[int] = None,
                 checkpoint_row: Optional[Dict[str, Any]] = None) -> None:
        """resume_after_update: the checkpoint's update (None: a fresh run); checkpoint_row: the
        updates.csv row of that update as the checkpoint saved it."""
        os.makedirs(directory, exist_ok=True)
        self.updates_path = os.path.join(directory, "updates.csv")
        self.episodes_path = os.path.join(directory, "episodes.csv")
        if resume_after_update is not None:
            _cut_torn_tail(self.updates_path)
            _drop_updates_after(self.updates_path, resume_after_update, checkpoint_row)
        self._updates = _CsvFile(self.updates_path, UPDATE_COLUMNS)
        self._episodes = _CsvFile(self.episodes_path, EPISODE_COLUMNS)

    def log_update(self, row: Dict[str, Any]) -> None:
        self._updates.write(row)

    def log_episode(self, ep: EpisodeRecord, update: int, wall_s: float, stage: int = 0) -> None:
        row: Dict[str, Any] = {
            "wall_s": wall_s, "update": update, "producer_id": ep.producer_id, "run_id": ep.run_id,
            "episode_id": ep.episode_id, "policy_version": ep.policy_version, "length": ep.length,
            "raw_return": ep.raw_return, "collisions": ep.collisions, "success": ep.success,
            "end_reason": ep.end_reason, "outcome": ep.outcome, "layout": ep.layout, "movers": ep.movers,
            "complete": ep.complete, "curriculum_stage": stage}
        row.update(zip(("end_x", "end_y", "end_z"), (float(x) for x in ep.end_position)))
        row.update({name: float(ep.terms[i]) for i, name in enumerate(TERM_NAMES)})
        self._episodes.write(row)

    def close(self) -> None:
        self._updates.close()
        self._episodes.close()


def episode_summary(episodes: List[EpisodeRecord]) -> Dict[str, float]:
    """Per-update means over the episodes that finished since the last update."""
    n = len(episodes)
    if n == 0:
        out = {k: float("nan") for k in ("success_rate", "mean_return", "mean_length", "collisions_per_episode")}
        out.update({f"mean_{t}": float("nan") for t in TERM_NAMES})
        out["episodes"] = 0
        return out
    out = {
        "episodes": n,
        "success_rate": sum(e.success for e in episodes) / n,
        "mean_return": sum(e.raw_return for e in episodes) / n,
        "mean_length": sum(e.length for e in episodes) / n,
        "collisions_per_episode": sum(e.collisions for e in episodes) / n,
    }
    out.update({f"mean_{t}": sum(float(e.terms[i]) for e in episodes) / n for i, t in enumerate(TERM_NAMES)})
    return out

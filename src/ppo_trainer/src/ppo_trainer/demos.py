"""Demonstration files of docs/imitation.md, written by the rollout worker with an expert
(`--expert=oracle --demo_out=FILE`): per step the observation, the expert's action for it and
the action flown. `read_demos` checks the header and returns the records as numpy arrays;
`episodes` cuts them into whole episodes, each in step order from step 0."""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

MAGIC = b"UAVDEMO1"
FLAG_COLLIDED, FLAG_TERMINATED, FLAG_TRUNCATED, FLAG_EXPERT = 1, 2, 4, 8


class DemoFileError(ValueError):
    """A file that is not a demonstration file of the expected kind: the message names it."""


def record_dtype(obs_dim: int, act_dim: int) -> np.dtype:
    return np.dtype([("episode_id", "<i8"), ("step", "<i4"), ("layout", "<i4"), ("movers", "<i4"),
                     ("obs", "<f4", (obs_dim,)), ("expert_u", "<f4", (act_dim,)), ("taken_u", "<f4", (act_dim,)),
                     ("reward", "<f4"), ("flags", "u1")])


@dataclass
class Demos:
    path: str
    header: Dict[str, Any]
    records: np.ndarray  # structured, record_dtype


@dataclass
class Episode:
    source: str  # file and episode id
    layout: int
    movers: int
    obs: np.ndarray       # (T, obs_dim) float32
    expert_u: np.ndarray  # (T, act_dim) float32
    expert_share: float   # of the steps the expert flew
    goal: bool            # terminated with a positive last reward: the goal bonus (a crash's is negative)
    ended: bool           # its last step terminated or truncated it (a worker stopped by max_steps cuts some)
    collided: Optional[np.ndarray] = None  # (T,) bool: a contact began at this step (None: not recorded)


def read_demos(path: str) -> Demos:
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 12 or data[:8] != MAGIC:
        raise DemoFileError(f"{path}: not a demonstration file (no {MAGIC.decode()} magic)")
    (n,) = struct.unpack_from("<I", data, 8)
    try:
        header = json.loads(data[12:12 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise DemoFileError(f"{path}: unreadable header ({err})") from None
    dtype = record_dtype(int(header["obs_dim"]), int(header["act_dim"]))
    if dtype.itemsize != int(header["record_bytes"]):
        raise DemoFileError(f"{path}: records of {header['record_bytes']} bytes, this reader's are {dtype.itemsize}")
    body = len(data) - 12 - n
    # A worker stopped mid-write leaves a partial last record: the whole ones are kept.
    records = np.frombuffer(data, dtype=dtype, count=body // dtype.itemsize, offset=12 + n)
    return Demos(path, header, records)


def episodes(demos: Sequence[Demos], obs_version: int) -> List[Episode]:
    """The whole episodes (from step 0, no step missing) of every file, for a model of
    obs_version; a file of another observation version is refused."""
    out: List[Episode] = []
    for d in demos:
        if int(d.header["obs_version"]) != obs_version:
            raise DemoFileError(f"{d.path}: observation version {d.header['obs_version']}, the model's is {obs_version}")
        r = d.records
        order = np.lexsort((r["step"], r["episode_id"]))
        r = r[order]
        cuts = np.flatnonzero(np.diff(r["episode_id"])) + 1
        for e in np.split(r, cuts):
            if len(e) == 0 or not np.array_equal(e["step"], np.arange(len(e))):
                continue
            last = int(e["flags"][-1])
            out.append(Episode(source=f"{d.path}#{int(e['episode_id'][0])}", layout=int(e["layout"][0]),
                               movers=int(e["movers"][0]),
                               obs=np.ascontiguousarray(e["obs"]), expert_u=np.ascontiguousarray(e["expert_u"]),
                               expert_share=float(np.mean((e["flags"] & FLAG_EXPERT) != 0)),
                               goal=bool(last & FLAG_TERMINATED) and float(e["reward"][-1]) > 0.0,
                               ended=bool(last & (FLAG_TERMINATED | FLAG_TRUNCATED)),
                               collided=(e["flags"] & FLAG_COLLIDED) != 0))
    return out

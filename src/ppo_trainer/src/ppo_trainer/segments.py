"""Assembly of rollout chunks into training segments, per (producer, run, episode).

A segment is a run of consecutive chunks of one episode, all fresh (the current policy
version) and all with their Transformer context at hand; it never crosses an episode, a gap
or a producer restart. Each live episode keeps its last `context_len` observations
(n_layers * (W - 1) for Transformer variants, DESIGN 4.5) across updates, stale chunks
included, so that a chunk that starts mid-episode can be replayed exactly; a chunk whose
context is not complete (an earlier chunk was lost) is dropped and counted. Finished episodes
are summarised from raw rewards for the logs.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Set, Tuple

import numpy as np

from ppo_trainer.lcm_codec import END_GOAL, Chunk

EpisodeKey = Tuple[int, int, int]  # (producer_id, run_id, episode_id)


@dataclass
class Segment:
    key: EpisodeKey
    chunks: List[Chunk]
    context_obs: np.ndarray  # (C, obs_dim): observations at steps [context_start, first_step)
    context_start: int

    @property
    def policy_version(self) -> int:
        return self.chunks[0].policy_version

    @property
    def first_step(self) -> int:
        return self.chunks[0].first_step

    @property
    def length(self) -> int:
        return sum(c.n for c in self.chunks)

    @property
    def terminated(self) -> bool:
        return bool(self.chunks[-1].terminated[-1])

    @property
    def bootstrap_value(self) -> float:
        return 0.0 if self.terminated else float(self.chunks[-1].bootstrap_value)

    @property
    def trainable_steps(self) -> int:
        """Steps that get an advantage: without a known bootstrap the last step only lends
        its value to the step before it."""
        known = self.terminated or math.isfinite(self.bootstrap_value)
        return self.length if known else self.length - 1

    def concat(self, name: str) -> np.ndarray:
        return np.concatenate([getattr(c, name) for c in self.chunks], axis=0)


@dataclass
class EpisodeRecord:
    """One finished episode, raw (unscaled) rewards."""
    producer_id: int
    run_id: int
    episode_id: int
    length: int
    raw_return: float
    terms: np.ndarray  # (5,) sums: goal, collision, stability, smoothness, progress
    collisions: int
    success: bool
    end_reason: int
    outcome: str  # lcm_codec.outcome_name: "success", "crashed_floor", ..., "timeout", "producer"
    end_position: Tuple[float, float, float]  # map (m), after the last step
    layout: int  # uav_sim layout id, -1 unknown to the producer
    movers: int  # moving obstacles in the episode's world, -1 unknown to the producer
    complete: bool  # every step from 0 was seen (no gap)
    policy_version: int


@dataclass
class SegmentCounters:
    context_gaps: int = 0  # fresh chunks dropped: their Transformer context had a gap
    episode_gaps: int = 0  # a chunk did not continue its episode where the last one ended
    closed_by_restart: int = 0  # episodes closed because their producer started a new run
    old_run_chunks: int = 0  # chunks of a run already closed by a restart, dropped
    timeouts: int = 0  # episodes closed because nothing arrived for episode_timeout_s


@dataclass
class _Episode:
    key: EpisodeKey
    next_step: int
    history: np.ndarray  # (k, obs_dim): observations at steps [next_step - k, next_step)
    complete: bool
    last_seen: float
    open: List[Chunk] = field(default_factory=list)
    open_context: Optional[np.ndarray] = None
    open_context_start: int = 0
    length: int = 0
    raw_return: float = 0.0
    terms: np.ndarray = field(default_factory=lambda: np.zeros(5))
    collisions: int = 0
    policy_version: int = 0


class SegmentBuilder:
    def __init__(self, obs_dim: int, context_len: int, episode_timeout_s: float = 120.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.obs_dim = obs_dim
        self.context_len = context_len
        self.episode_timeout_s = episode_timeout_s
        self.clock = clock
        self.counters = SegmentCounters()
        self._episodes: Dict[EpisodeKey, _Episode] = {}
        self._closed: List[Segment] = []
        self._finished: List[EpisodeRecord] = []
        self._run_of: Dict[int, int] = {}
        self._dead_runs: Dict[int, Set[int]] = {}

    # ----- intake side -----
    def add(self, chunk: Chunk, fresh: bool) -> bool:
        """Takes one accepted chunk in arrival order; returns True if it joined a segment."""
        pid, run = chunk.producer_id, chunk.run_id
        if run in self._dead_runs.get(pid, ()):
            self.counters.old_run_chunks += 1
            return False
        current = self._run_of.get(pid)
        if current is not None and current != run:
            self._close_run(pid, current)
        self._run_of[pid] = run
        key = (pid, run, chunk.episode_id)
        ep = self._episodes.get(key)
        now = self.clock()
        if ep is None:
            ep = _Episode(key=key, next_step=chunk.first_step, history=self._empty(),
                          complete=chunk.first_step == 0, last_seen=now)
            self._episodes[key] = ep
        elif chunk.first_step != ep.next_step:
            self.counters.episode_gaps += 1
            self._close_open(ep)
            ep.history = self._empty()
            ep.next_step = chunk.first_step
            ep.complete = False
        joined = False
        need_from = self._context_from(chunk)
        history_start = ep.next_step - ep.history.shape[0]
        if fresh and history_start <= need_from:
            if ep.open and (ep.open[-1].policy_version != chunk.policy_version
                            or chunk.memory_start < ep.open[-1].memory_start):
                self._close_open(ep)
            if not ep.open:
                ep.open_context = ep.history[need_from - history_start:]
                ep.open_context_start = need_from
            ep.open.append(chunk)
            joined = True
        else:
            self._close_open(ep)
            if fresh:
                self.counters.context_gaps += 1
        if self.context_len > 0:
            ep.history = np.concatenate([ep.history, chunk.obs], axis=0)[-self.context_len:]
        ep.next_step = chunk.end_step
        ep.last_seen = now
        ep.length += chunk.n
        ep.raw_return += float(chunk.reward.astype(np.float64).sum())
        ep.terms += chunk.reward_terms.astype(np.float64).sum(axis=0)
        ep.collisions += int(chunk.collided.sum())
        ep.policy_version = chunk.policy_version
        if chunk.ends_episode:
            self._close_open(ep)
            self._finished.append(EpisodeRecord(
                producer_id=pid, run_id=run, episode_id=chunk.episode_id, length=ep.length,
                raw_return=ep.raw_return, terms=ep.terms.copy(), collisions=ep.collisions,
                success=chunk.end_reason == END_GOAL, end_reason=chunk.end_reason,
                outcome=chunk.outcome, end_position=chunk.end_position, layout=chunk.end_layout,
                movers=chunk.end_movers, complete=ep.complete, policy_version=chunk.policy_version))
            del self._episodes[key]
        return joined

    def expire(self) -> List[EpisodeKey]:
        """Closes episodes that sent nothing for episode_timeout_s (a producer died or its
        final chunk was lost); returns their keys."""
        now = self.clock()
        dead = [k for k, ep in self._episodes.items() if now - ep.last_seen > self.episode_timeout_s]
        for k in dead:
            self._close_open(self._episodes.pop(k))
            self.counters.timeouts += 1
        return dead

    # ----- trainer side -----
    def fresh_steps(self, min_version: int = 0) -> int:
        """Trainable steps ready now from policy versions >= min_version."""
        return sum(s.trainable_steps for s in self._pending() if s.policy_version >= min_version)

    def take(self, min_version: int) -> List[Segment]:
        """Every closed and open segment of a version >= min_version (older ones are
        discarded); open episodes stay live (their history continues) and start a new segment
        with their next chunk."""
        out = [s for s in self._pending() if s.policy_version >= min_version]
        self._closed = []
        for ep in self._episodes.values():
            ep.open = []
            ep.open_context = None
        return out

    def pop_finished(self) -> List[EpisodeRecord]:
        out, self._finished = self._finished, []
        return out

    @property
    def live_episodes(self) -> int:
        return len(self._episodes)

    # ----- internals -----
    def _context_from(self, chunk: Chunk) -> int:
        """First step whose observation the chunk needs as context."""
        if self.context_len == 0:
            return chunk.first_step
        return max(chunk.memory_start, chunk.first_step - self.context_len)

    def _empty(self) -> np.ndarray:
        return np.zeros((0, self.obs_dim), dtype=np.float32)

    def _segment_of(self, ep: _Episode) -> Segment:
        return Segment(key=ep.key, chunks=list(ep.open), context_obs=ep.open_context,
                       context_start=ep.open_context_start)

    def _close_open(self, ep: _Episode) -> None:
        if ep.open:
            self._closed.append(self._segment_of(ep))
            ep.open = []
            ep.open_context = None

    def _pending(self) -> List[Segment]:
        return self._closed + [self._segment_of(ep) for ep in self._episodes.values() if ep.open]

    def _close_run(self, pid: int, run: int) -> None:
        for key in [k for k in self._episodes if k[0] == pid and k[1] == run]:
            self._close_open(self._episodes.pop(key))
            self.counters.closed_by_restart += 1
        self._dead_runs.setdefault(pid, set()).add(run)

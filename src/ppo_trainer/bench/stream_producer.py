"""A Python rollout producer: the torch streaming policy on small numpy environments, emitting
the same rollout chunks as the C++ producers (docs/lcm_protocol.md), in process or over LCM.

It exists to exercise the trainer end to end without the simulator (tests, intake benchmark)
and as the reference for the producer rules: chunks of 32 steps, the LSTM state before each
chunk, bootstrap values, step quotas, and a weight swap mid-episode that keeps the LSTM state
and rebuilds the attention cache from the episode's last n_layers*(W-1) observations with the
new weights (the trainer then replays the chunk exactly, memory_start stays 0).

    python src/ppo_trainer/bench/stream_producer.py --prefix P_ --key-file KEY --producer-id 1
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import re
import threading
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np
import torch

from ppo_trainer import lcm_codec as codec
from ppo_trainer.lcm_codec import Announce, Chunk
from ppo_trainer.model import PolicyNet, log_prob
from ppo_trainer.observation import OBS_DIM



@dataclass
class ToyCorridorConfig:
    goal_distance_m: float = 8.0
    half_width_m: float = 2.0
    back_wall_m: float = -1.0  # out of bounds behind the start
    dt_s: float = 0.05
    t_max: int = 120
    goal_radius_m: float = 0.5
    goal_reward: float = 100.0
    crash_reward: float = -20.0
    progress_k: float = 10.0
    smoothness: float = 0.01
    gamma: float = 0.99
    action_limits: Tuple[float, float, float, float] = (3.0, 1.0, 1.0, 1.0)


class ToyCorridorEnv:
    """A planar point mass in a 4 m wide corridor flying to a goal 8 m ahead, observed with
    the observation v2 layout (ranges to the side walls, velocity, gravity, goal, altitude):
    cheap, deterministic per seed, and learnable in a few updates. Not the simulator."""

    def __init__(self, seed: int, cfg: Optional[ToyCorridorConfig] = None) -> None:
        self.cfg = cfg or ToyCorridorConfig()
        self.rng = np.random.default_rng(seed)
        ang = -math.pi + np.arange(360) * (2 * math.pi / 360)
        self._sin = np.sin(ang)
        self.reset()

    def reset(self) -> np.ndarray:
        self.pos = np.array([0.0, self.rng.uniform(-1.0, 1.0)])
        self.vel = np.zeros(2)
        self.goal = np.array([self.cfg.goal_distance_m, self.rng.uniform(-1.0, 1.0)])
        self.t = 0
        return self._obs()

    def _obs(self) -> np.ndarray:
        c = self.cfg
        o = np.zeros(OBS_DIM, np.float32)
        y = self.pos[1]
        with np.errstate(divide="ignore"):
            r = np.where(self._sin > 1e-9, (c.half_width_m - y) / self._sin,
                         np.where(self._sin < -1e-9, (-c.half_width_m - y) / self._sin, np.inf))
        o[:360] = np.clip(r / 5.0, 0.0, 1.0)
        o[360] = self.vel[0] / c.action_limits[0]
        o[361] = self.vel[1] / c.action_limits[1]
        o[365] = -1.0
        rel = self.goal - self.pos
        dist = float(np.linalg.norm(rel))
        o[366:368] = rel / dist if dist >= 1e-3 else 0.0
        o[369] = min(dist, 30.0) / 30.0
        o[370] = 1.5 / 5.0  # flies level at 1.5 m
        return o

    def step(self, u: np.ndarray) -> Tuple[np.ndarray, float, np.ndarray, bool, bool, bool, int, int]:
        """(next obs, reward, terms[5], collided, terminated, truncated, end_reason, end_outcome).
        Leaving the corridor sideways or backwards is out of bounds (out_side, out_back)."""
        c = self.cfg
        d_prev = float(np.linalg.norm(self.goal - self.pos))
        new_vel = np.clip(u[:2], -1.0, 1.0) * np.asarray(c.action_limits[:2])
        terms = np.zeros(5, np.float32)
        terms[3] = -c.smoothness * float(np.linalg.norm(new_vel - self.vel))
        self.vel = new_vel
        self.pos = self.pos + c.dt_s * self.vel
        self.t += 1
        d = float(np.linalg.norm(self.goal - self.pos))
        reached = d < c.goal_radius_m
        out_side, out_back = abs(self.pos[1]) > c.half_width_m, self.pos[0] < c.back_wall_m
        crashed = out_side or out_back
        terminated = reached or crashed
        terms[4] = c.progress_k * (d_prev - (0.0 if terminated else c.gamma * d))
        if reached:
            terms[0] = c.goal_reward
        if crashed:
            terms[1] = c.crash_reward
        truncated = not terminated and self.t >= c.t_max
        reason, outcome = ((codec.END_GOAL, codec.OUTCOME_SUCCESS) if reached
                           else (codec.END_OUT_OF_BOUNDS, codec.OUTCOME_NAMES.index("out_side")) if out_side
                           else (codec.END_OUT_OF_BOUNDS, codec.OUTCOME_NAMES.index("out_back")) if out_back
                           else (codec.END_TIME_LIMIT, codec.OUTCOME_TIMEOUT) if truncated
                           else (codec.END_NONE, codec.OUTCOME_NONE))
        return self._obs(), float(terms.sum()), terms, crashed, terminated, truncated, reason, outcome

    @property
    def position(self) -> Tuple[float, float, float]:
        return (float(self.pos[0]), float(self.pos[1]), 0.0)


class SequenceCounter:
    def __init__(self) -> None:
        self._next = 0
        self._lock = threading.Lock()

    def next(self) -> int:
        with self._lock:
            n = self._next
            self._next += 1
            return n

    def last(self) -> int:
        """The last number handed out, -1 before the first."""
        with self._lock:
            return self._next - 1


class PyChunkWriter:
    """The rules of the C++ uav_nav_lcm::ChunkWriter: a full chunk waits for the next step's
    value as its bootstrap; an episode end emits at once; flush() emits with bootstrap NaN."""

    def __init__(self, producer_id: int, run_id: int, sink: Callable[[Chunk], None],
                 sequence: Optional[SequenceCounter] = None, steps_per_chunk: int = codec.MAX_CHUNK_STEPS) -> None:
        self.producer_id, self.run_id = producer_id, run_id
        self.sink = sink
        self.sequence = sequence or SequenceCounter()
        self.steps_per_chunk = steps_per_chunk
        self.episode_id = 0
        self.step = 0
        self.memory_start = 0
        self._rows: List[dict] = []
        self._lstm: Optional[Tuple[np.ndarray, np.ndarray]] = None
        self._split = False

    def begin_episode(self, episode_id: int) -> None:
        if self._rows:
            self._emit(math.nan, codec.END_NONE)
        self.episode_id, self.step, self.memory_start, self._split = episode_id, 0, 0, False

    def add_step(self, row: dict, lstm: Optional[Tuple[np.ndarray, np.ndarray]]) -> None:
        """row: obs, u, log_prob, value, reward, terms, collided, terminated, truncated, version."""
        if self._rows and (len(self._rows) == self.steps_per_chunk or self._split
                           or row["version"] != self._rows[0]["version"]):
            same = row["version"] == self._rows[0]["version"]
            self._emit(row["value"] if same else math.nan, codec.END_NONE)
        if self._split:
            self.memory_start, self._split = self.step, False
        if not self._rows:
            self._first_step = self.step
            self._lstm = lstm
        self._rows.append(row)
        self.step += 1

    def end_episode(self, reason: int, bootstrap_value: float, outcome: int,
                    position: Tuple[float, float, float]) -> None:
        if self._rows:
            if reason == codec.END_PRODUCER:
                self._rows[-1]["truncated"] = True
            self._emit(0.0 if self._rows[-1]["terminated"] else bootstrap_value, reason, outcome, position)

    def flush(self) -> None:
        if self._rows and not (self._rows[-1]["terminated"] or self._rows[-1]["truncated"]):
            self._emit(math.nan, codec.END_NONE)

    def reset_memory(self) -> None:
        self._split = True

    def _emit(self, bootstrap: float, reason: int, outcome: int = codec.OUTCOME_NONE,
              position: Tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        rows = self._rows
        col = lambda k, dt: np.asarray([r[k] for r in rows], dtype=dt)  # noqa: E731
        h, c = self._lstm if self._lstm is not None else (None, None)
        self.sink(Chunk(
            producer_id=self.producer_id, run_id=self.run_id, episode_id=self.episode_id,
            sequence=self.sequence.next(), first_step=self._first_step, memory_start=self.memory_start,
            policy_version=rows[0]["version"], obs=np.stack([r["obs"] for r in rows]).astype(np.float32),
            u=col("u", np.float32), log_prob=col("log_prob", np.float32), value=col("value", np.float32),
            reward=col("reward", np.float32), reward_terms=col("terms", np.float32),
            collided=col("collided", bool), terminated=col("terminated", bool),
            truncated=col("truncated", bool), end_reason=reason, end_outcome=outcome, end_position=position,
            # No uav_sim layout (-1 at an end, 0 on other chunks); the toy corridor has no movers.
            end_layout=0 if reason == codec.END_NONE else -1, end_movers=0,
            lstm_h=h, lstm_c=c,
            bootstrap_value=float(bootstrap)))
        self._rows = []


class StreamProducer:
    """n_envs ToyCorridorEnv streams driven by one torch PolicyNet in its streaming form."""

    def __init__(self, model: PolicyNet, version: int, producer_id: int, run_id: int,
                 sink: Callable[[Chunk], None], n_envs: int = 1, seed: int = 0,
                 env_config: Optional[ToyCorridorConfig] = None, reset_memory_on_swap: bool = False) -> None:
        self.model, self.version = model.eval(), version
        self.rng = np.random.default_rng(seed)
        self.reset_memory_on_swap = reset_memory_on_swap
        self.sequence = SequenceCounter()
        self.envs = [ToyCorridorEnv(seed * 1000 + i, env_config) for i in range(n_envs)]
        self.writers = [PyChunkWriter(producer_id, run_id, sink, self.sequence) for _ in range(n_envs)]
        self.states = [model.initial_state() for _ in range(n_envs)]
        self.obs = [env.reset() for env in self.envs]
        self.history: List[List[Tuple[np.ndarray, int]]] = [[] for _ in range(n_envs)]  # (obs, pos)
        self.started = [False] * n_envs
        self._next_episode = 0
        self.steps_done = 0
        for i in range(n_envs):
            self._begin(i)

    def _begin(self, i: int) -> None:
        self.writers[i].begin_episode(self._next_episode)
        self._next_episode += 1
        self.started[i] = True
        self.history[i] = []

    def set_policy(self, model: PolicyNet, version: int) -> None:
        """Hot swap between ticks. Each live stream keeps its LSTM state and gets its attention
        cache rebuilt from its last observations with the new weights (or, with
        reset_memory_on_swap, restarts its memory and tells the trainer via memory_start)."""
        model.eval()
        c = model.config
        keep = c.n_layers * (c.window - 1)
        for i, st in enumerate(self.states):
            new = model.initial_state()
            if self.started[i]:  # the next step starts an episode anyway
                self.states[i] = new
                continue
            if self.reset_memory_on_swap:
                self.writers[i].reset_memory()
                self.history[i] = []
                self.started[i] = True
                self.states[i] = new
                continue
            if c.has_transformer and self.history[i]:
                past = self.history[i][-keep:]
                new.started, new.step = True, past[0][1]
                with torch.no_grad():
                    for obs, pos in past:
                        model.step(torch.from_numpy(obs), pos == 0, new)
            new.started, new.step = True, st.step
            if c.has_lstm:
                new.h.copy_(st.h)
                new.c.copy_(st.c)
            self.states[i] = new
        self.model, self.version = model, version

    @torch.no_grad()
    def step_all(self) -> int:
        """One step of every environment; returns steps taken."""
        m = self.model
        for i, env in enumerate(self.envs):
            st = self.states[i]
            start = self.started[i]
            lstm = (st.h.numpy().copy(), st.c.numpy().copy()) if m.config.has_lstm else None
            if start and lstm is not None:
                lstm = (np.zeros_like(lstm[0]), np.zeros_like(lstm[1]))
            obs = self.obs[i]
            out = m.step(torch.from_numpy(obs), start, st)
            std = np.exp(out.log_std.numpy())
            u = (out.mean.numpy() + std * self.rng.standard_normal(4)).astype(np.float32)
            lp = float(log_prob(out.mean, out.log_std, torch.from_numpy(u)))
            nxt, reward, terms, collided, term, trunc, reason, outcome = env.step(u)
            pos = st.step - 1
            self.history[i].append((obs, pos))
            del self.history[i][:-2 * m.config.window]
            self.writers[i].add_step({"obs": obs, "u": u, "log_prob": lp, "value": float(out.value),
                                      "reward": reward, "terms": terms, "collided": collided,
                                      "terminated": term, "truncated": trunc, "version": self.version}, lstm)
            self.started[i] = False
            if term or trunc:
                bootstrap = 0.0 if term else float(m.step(torch.from_numpy(nxt), False, st).value)
                self.writers[i].end_episode(reason, bootstrap, outcome, env.position)
                nxt = env.reset()
                self._begin(i)
            self.obs[i] = nxt
        self.steps_done += len(self.envs)
        return len(self.envs)

    def run(self, n_steps: int) -> None:
        """At least n_steps steps (whole rounds over the envs), then flush partial chunks."""
        done = 0
        while done < n_steps:
            done += self.step_all()
        self.flush()

    def flush(self) -> None:
        for w in self.writers:
            w.flush()


class LcmStreamProducer:
    """StreamProducer behind the LCM protocol: waits for a verified announce, loads the weight
    file it names (SHA-256 of the whole file checked), produces its quota, waits again, saying
    so on the status channel every status_period_s while it waits (liveness)."""

    def __init__(self, url: str, prefix: str, key: bytes, producer_id: int, n_envs: int = 1,
                 seed: int = 0, run_id: Optional[int] = None, env_config: Optional[ToyCorridorConfig] = None,
                 pace_s: float = 0.0, status_period_s: float = 0.5) -> None:
        import lcm
        self.key = key
        self.lc = lcm.LCM(url)
        self.rollout_channel = codec.rollout_channel(prefix)
        self.policy_channel = codec.policy_channel(prefix)
        self.status_channel = codec.status_channel(prefix)
        self.status_period_s = status_period_s
        self.statuses_sent = 0
        self._last_status: Optional[Tuple[float, codec.Status]] = None
        self.producer_id = producer_id
        self.run_id = run_id if run_id is not None else int.from_bytes(os.urandom(7), "big")
        self.n_envs, self.seed, self.env_config = n_envs, seed, env_config
        self.pace_s = pace_s
        self.session: Optional[int] = None
        self.announce: Optional[Announce] = None
        self.quota_used = 0
        self.producer: Optional[StreamProducer] = None
        self.errors: Dict[str, int] = {}
        self.lc.subscribe(re.escape(self.policy_channel), self._on_announce)
        self._pending: Optional[Tuple[int, Announce]] = None

    def _on_announce(self, channel: str, data: bytes) -> None:
        try:
            session, payload = codec.open_envelope(self.key, channel, data)
            a = codec.decode_announce(payload)
        except ValueError as e:
            self.errors[type(e).__name__] = self.errors.get(type(e).__name__, 0) + 1
            return
        self._pending = (session, a)

    def _publish(self, chunk: Chunk) -> None:
        self.lc.publish(self.rollout_channel, codec.seal(self.key, self.rollout_channel, self.session,
                                                         codec.encode_chunk(chunk)))
        if self.pace_s:
            time.sleep(self.pace_s)

    def _adopt(self, session: int, a: Announce) -> None:
        from ppo_trainer.weights import load_policy
        same = self.announce is not None and self.session == session and a.version == self.announce.version
        if same:
            self.announce = a  # a repeat, maybe with a larger quota
            return
        if self.announce is not None and self.session == session and a.version < self.announce.version:
            return
        with open(a.path, "rb") as f:
            if hashlib.sha256(f.read()).digest() != a.sha256:
                self.errors["sha256"] = self.errors.get("sha256", 0) + 1
                return
        model, _ = load_policy(a.path)
        self.session, self.announce, self.quota_used = session, a, 0
        if self.producer is None:
            self.producer = StreamProducer(model, a.version, self.producer_id, self.run_id, self._publish,
                                           self.n_envs, self.seed, self.env_config)
        else:
            self.producer.set_policy(model, a.version)

    def run(self, stop: threading.Event, max_steps: Optional[int] = None) -> None:
        """Until stop is set (or max_steps steps are done): handle announces, step within quota."""
        while not stop.is_set():
            if max_steps is not None and self.producer is not None and self.producer.steps_done >= max_steps:
                break
            self.lc.handle_timeout(0 if self._can_step() else 20)
            if self._pending is not None:
                session, a = self._pending
                self._pending = None
                self._adopt(session, a)
            if self._can_step():
                self._last_status = None
                self.quota_used += self.producer.step_all()
                if not self._can_step():
                    self.producer.flush()
            elif self.producer is not None and self.announce is not None:
                self._report_wait()

    def _report_wait(self) -> None:
        """The quota is used up: a status now if it is new, else once per status_period_s."""
        st = codec.Status(producer_id=self.producer_id, run_id=self.run_id, policy_version=self.announce.version,
                          quota=self.announce.quota_for(self.producer_id), steps=self.quota_used,
                          last_sequence=self.producer.sequence.last())
        now = time.monotonic()
        if self._last_status is not None and self._last_status[1] == st \
                and now - self._last_status[0] < self.status_period_s:
            return
        self.lc.publish(self.status_channel, codec.seal(self.key, self.status_channel, self.session,
                                                        codec.encode_status(st)))
        self._last_status = (now, st)
        self.statuses_sent += 1

    def _can_step(self) -> bool:
        return (self.producer is not None and self.announce is not None
                and self.quota_used + self.n_envs <= self.announce.quota_for(self.producer_id))


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--url", default=os.environ.get("UAVNAV_LCM_URL", codec.DEFAULT_URL))
    p.add_argument("--prefix", default=codec.DEFAULT_PREFIX)
    p.add_argument("--key-file", required=True)
    p.add_argument("--producer-id", type=int, required=True)
    p.add_argument("--run-id", type=int, default=None)
    p.add_argument("--envs", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--max-steps", type=int, default=None)
    p.add_argument("--duration-s", type=float, default=None)
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    prod = LcmStreamProducer(args.url, args.prefix, codec.read_key_file(args.key_file), args.producer_id,
                             args.envs, args.seed, args.run_id)
    stop = threading.Event()
    if args.duration_s is not None:
        timer = threading.Timer(args.duration_s, stop.set)
        timer.daemon = True
        timer.start()
    try:
        prod.run(stop, args.max_steps)
    except KeyboardInterrupt:
        pass
    stop.set()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

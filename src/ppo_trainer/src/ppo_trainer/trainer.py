"""The trainer: LCM intake -> segments -> PPO update -> weight file -> announce -> checkpoint.

`Trainer.poll()` is one turn of the loop (the rospy node calls it, or `run()` loops over it
with a tqdm bar): drain the intake, assemble segments, and once `steps_per_update` fresh steps
of the current policy version are in (and every producer has delivered its quota or said it
waits, or a short grace has passed), update, export the next version atomically, announce it
with each producer's step quota, and checkpoint every `checkpoint_every` updates. Chunks may
also be fed directly with `feed()` (no LCM), statuses with `on_status()`, which is how the
offline tests drive it.

Liveness (docs/lcm_protocol.md): chunks get lost, so a producer that used its quota says so
(a producer_status); while the batch is short the trainer tops that producer's quota up by
what is missing. If nothing fresh arrives for `stall_timeout_s` (statuses lost too, a producer
died) every producer known for the version is topped up. A top-up that brings nothing is not
repeated: the trainer trains on what it has. Loss never stops a run.

    python -m ppo_trainer.trainer --config src/ppo_trainer/config/trainer.yaml [--out DIR]

SIGINT and SIGTERM stop it after the update in progress: it checkpoints, closes its logs and
exits 0 (a second signal interrupts at once, keeping the last checkpoint).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import math
import os
import re
import signal
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Dict, List, NamedTuple, Optional, Tuple, Union

import numpy as np
import torch

from ppo_trainer import checkpoint as ckpt
from ppo_trainer import lcm_codec as codec
from ppo_trainer.config_file import load_config_file
from ppo_trainer.curriculum import Curriculum, CurriculumConfig
from ppo_trainer.intake import ChunkIntake, IntakeCounters, LcmIntake
from ppo_trainer.lcm_codec import Announce, Chunk, Status
from ppo_trainer.model import VARIANTS, PolicyConfig, PolicyNet, scale_state_inputs
from ppo_trainer.observation import OBS_VERSION
from ppo_trainer.ppo import PPOConfig, PPOUpdater, UpdateStats, build_batch, context_length
from ppo_trainer.reward_scale import RewardScaler, RunningMeanStd
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.threads import compute_threads, set_compute_threads
from ppo_trainer.train_log import TrainLog, episode_summary
from ppo_trainer.weights import encode_weight_file, load_policy, write_bytes_atomic


@dataclass
class TrainerConfig:
    # model (docs/model.md)
    variant: str = "dual"
    fusion: Optional[str] = None
    window: int = 64
    t_max: int = 600
    action_limits: Tuple[float, ...] = (3.0, 1.0, 1.0, 1.0)
    log_std_init: Union[float, Tuple[float, ...]] = -1.0  # one number or one per action dimension
    obs_version: int = OBS_VERSION  # the lidar encoding trained (docs/design.md, observation)
    log_std_min: float = -5.0
    log_std_max: float = 0.0
    # The first encoder layer's weights for the 11 non-lidar inputs (velocity, gravity, goal,
    # altitude) are drawn this many times larger than the lidar's (docs/training.md, probe R1).
    state_input_gain: float = 1.0
    # A weight file whose network a fresh run starts from (fine-tuning; the optimiser, reward
    # scale and step count start anew). Its model config must equal this run's. Ignored on resume.
    init_weights: Optional[str] = None
    # PPO (paper Table 1; DESIGN 5)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    steps_per_update: int = 2048
    total_steps: int = 3_000_000
    max_lag: int = 0
    reward_scale: bool = True
    reward_clip: float = 10.0
    # Observation normalisation (running mean/std written into the weight file after each
    # update). Off by default: DESIGN 4.2 already scales every input to O(1).
    obs_norm: bool = False
    obs_norm_min_std: float = 1e-2
    seed: int = 0
    # Compute threads (torch and OpenBLAS) from the batch to the announce, while the producers
    # wait for the next version and the cores are free; one otherwise (docs/training.md, Speed).
    update_threads: int = 2
    # files
    out_dir: str = "runs/train"
    checkpoint_every: int = 1
    keep_weight_files: int = 5
    # Every version divisible by this is kept too (0: none), for select_weights.
    snapshot_every: int = 0
    resume: bool = True
    # LCM (docs/lcm_protocol.md)
    lcm_url: str = codec.DEFAULT_URL
    channel_prefix: str = codec.DEFAULT_PREFIX
    key_file: str = "config/lcm_hmac.key"
    expected_producers: int = 1
    quota_margin: int = 32
    announce_period_s: float = 1.0
    # Also send each weight file in policy_blob_piece messages on <prefix>BLOB, for producers
    # that cannot read the announced path (weights_transport: blob), again every blob_period_s.
    send_blob: bool = False
    blob_period_s: float = 2.0
    stall_timeout_s: float = 5.0
    quota_grace_s: float = 0.5
    episode_timeout_s: float = 120.0
    max_queue: int = 8192
    progress_bar: bool = True

    @classmethod
    def from_dict(cls, d: Dict[str, Any]) -> "TrainerConfig":
        d = dict(d)
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(d) - names
        if unknown:
            raise ValueError(f"unknown trainer config keys: {sorted(unknown)}")
        curriculum = CurriculumConfig(**(d.pop("curriculum", {}) or {}))
        ppo = d.pop("ppo", {}) or {}
        ppo_names = {f.name for f in dataclasses.fields(PPOConfig)}
        if set(ppo) - ppo_names:
            raise ValueError(f"unknown ppo config keys: {sorted(set(ppo) - ppo_names)}")
        if "action_limits" in d:
            d["action_limits"] = tuple(float(a) for a in d["action_limits"])
        if isinstance(d.get("log_std_init"), list):
            d["log_std_init"] = tuple(float(a) for a in d["log_std_init"])
        return cls(ppo=PPOConfig(**ppo), curriculum=curriculum, **d)

    @classmethod
    def from_yaml(cls, path: str) -> "TrainerConfig":
        """A trainer YAML, over the file its `base:` names if it names one (config_file)."""
        return cls.from_dict(load_config_file(path))

    def to_dict(self) -> Dict[str, Any]:
        d = asdict(self)
        d["action_limits"] = list(self.action_limits)
        if isinstance(self.log_std_init, tuple):
            d["log_std_init"] = list(self.log_std_init)
        return d

    def policy_config(self) -> PolicyConfig:
        return PolicyConfig(variant=self.variant, fusion=self.fusion, obs_version=self.obs_version,
                            window=self.window, t_max=self.t_max, action_limits=tuple(self.action_limits),
                            log_std_init=self.log_std_init, log_std_min=self.log_std_min,
                            log_std_max=self.log_std_max)


class TopUp(NamedTuple):
    time: float
    fresh: int  # fresh steps of the version when it was made
    producers: Tuple[int, ...]


@dataclass
class UpdateResult:
    update: int
    policy_version: int  # the version just exported
    training_step: int
    stats: UpdateStats
    row: Dict[str, Any]  # what went into updates.csv


class Trainer:
    def __init__(self, cfg: TrainerConfig, use_lcm: bool = True,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if cfg.update_threads < 1:
            raise ValueError(f"update_threads must be >= 1, got {cfg.update_threads}")
        set_compute_threads(1)
        self.cfg = cfg
        self.clock = clock
        self.t0 = clock()
        torch.manual_seed(cfg.seed)
        np.random.seed(cfg.seed)
        if cfg.snapshot_every < 0:
            raise ValueError(f"snapshot_every must be >= 0, got {cfg.snapshot_every}")
        if not cfg.state_input_gain > 0:
            raise ValueError(f"state_input_gain must be > 0, got {cfg.state_input_gain}")
        self.model = PolicyNet(cfg.policy_config())
        scale_state_inputs(self.model, cfg.state_input_gain)
        self.updater = PPOUpdater(self.model, cfg.ppo, seed=cfg.seed)
        self.scaler = RewardScaler(cfg.ppo.gamma, cfg.reward_clip)
        self.obs_rms = RunningMeanStd.of_shape((self.model.config.obs_dim,))
        self.curriculum = Curriculum(cfg.curriculum)
        self.stage_of_version: Dict[int, int] = {}
        self.segments = SegmentBuilder(self.model.config.obs_dim, context_length(self.model),
                                       cfg.episode_timeout_s, clock)
        self.version = 0
        self.training_step = 0
        self.update_index = 0
        self.episodes_total = 0
        self._last_row: Optional[Dict[str, Any]] = None  # updates.csv row of update_index, checkpointed with it
        self.weights_dir = os.path.join(cfg.out_dir, "weights")
        self.checkpoint_path = os.path.join(cfg.out_dir, "checkpoint.pt")
        self.log_dir = os.path.join(cfg.out_dir, "logs")
        os.makedirs(self.weights_dir, exist_ok=True)
        if not cfg.resume and os.path.exists(self.checkpoint_path):
            raise ValueError(f"{self.checkpoint_path} exists and resume is off: resume it or use "
                             f"another out_dir (nothing is overwritten)")
        self.resumed = cfg.resume and self._resume()
        if not self.resumed and cfg.init_weights:
            self._load_init_weights(cfg.init_weights)
        self.log = TrainLog(self.log_dir, self.update_index if self.resumed else None, self._last_row)
        # A new session on every start: chunks signed for an earlier session are refused.
        self.session_id = int.from_bytes(os.urandom(8), "big") >> 1
        self.intake: Optional[ChunkIntake] = None
        self._lc_pub = None
        if use_lcm:
            import lcm
            key = codec.read_key_file(cfg.key_file)
            self._key = key
            self.intake = LcmIntake(cfg.lcm_url, key, codec.rollout_channel(cfg.channel_prefix),
                                    self.session_id, self.model.config.obs_dim, cfg.max_queue,
                                    codec.status_channel(cfg.channel_prefix))
            self._lc_pub = lcm.LCM(cfg.lcm_url)
        self.policy_channel = codec.policy_channel(cfg.channel_prefix)
        self.quotas: Dict[int, int] = {}
        self.default_quota = math.ceil(cfg.steps_per_update / max(1, cfg.expected_producers)) + cfg.quota_margin
        self.delivered: Dict[int, int] = {}
        # The newest status of each producer that waits at this version's quota.
        self.waiting: Dict[int, Status] = {}
        self.top_ups = 0  # quota raises answering a status
        self.stall_top_ups = 0  # quota raises after stall_timeout_s without progress
        self.short_batches = 0  # updates on fewer than steps_per_update steps (a top-up brought none)
        self._last_top_up: Optional[TopUp] = None  # of this version
        self._train_short = False
        self.announce: Optional[Announce] = None
        self._last_announce = -math.inf
        self._blob: List[bytes] = []  # the current version's pieces, sealed
        self._last_blob = -math.inf
        self._last_progress = clock()
        self._reached_at: Optional[float] = None
        self._episodes_since: List = []
        self._export()

    def _load_init_weights(self, path: str) -> None:
        start, _ = load_policy(path)
        if start.config.obs_version != self.model.config.obs_version:
            raise ValueError(f"init_weights {path}: observation version {start.config.obs_version}, the "
                             f"trainer's obs_version is {self.model.config.obs_version}: set obs_version: "
                             f"{start.config.obs_version} in the trainer config to fine-tune it")
        # log_std_init is not in a weight file (the file carries the log-std itself).
        if dataclasses.replace(start.config, log_std_init=self.model.config.log_std_init) != self.model.config:
            raise ValueError(f"init_weights {path}: model config {start.config.to_dict()} differs from "
                             f"the configured {self.model.config.to_dict()}")
        self.model.load_state_dict(start.state_dict())

    # ----- checkpoint -----
    def _resume(self) -> bool:
        state = ckpt.load(self.checkpoint_path)
        if state is None:
            return False
        if PolicyConfig.from_dict(state["config"]) != self.model.config:
            raise ValueError(f"{self.checkpoint_path}: model config {state['config']} differs from "
                             f"the configured {self.model.config.to_dict()}")
        self.model.load_state_dict(state["model"])
        self.updater.load_state_dict(state["updater"])
        self.scaler.load_state_dict(state["reward_scaler"])
        self.obs_rms.load_state_dict(state["obs_rms"])
        self.version = int(state["policy_version"])
        self.training_step = int(state["training_step"])
        self.update_index = int(state["update"])
        self.episodes_total = int(state["episodes_total"])
        self.curriculum.load_state_dict(state.get("curriculum", {"stage": 0, "recent": []}))
        self._last_row = state.get("update_row")
        return True

    def save_checkpoint(self) -> None:
        ckpt.save(self.checkpoint_path, {
            **ckpt.model_state(self.model, self.version, self.training_step),
            "update": self.update_index, "episodes_total": self.episodes_total,
            "updater": self.updater.state_dict(), "reward_scaler": self.scaler.state_dict(),
            "obs_rms": self.obs_rms.state_dict(), "curriculum": self.curriculum.state_dict(),
            "trainer_config": self.cfg.to_dict(), "update_row": self._last_row})

    # ----- weights and announces -----
    def weight_path(self, version: int) -> str:
        return os.path.abspath(os.path.join(self.weights_dir, f"policy_{version:06d}.uavw"))

    def _export(self) -> None:
        data = encode_weight_file(self.model, self.version, self.training_step, reference_form="sequence")
        path = self.weight_path(self.version)
        write_bytes_atomic(path, data)
        write_bytes_atomic(os.path.join(self.weights_dir, "policy_latest.uavw"), data)
        for old in sorted(f for f in os.listdir(self.weights_dir) if re.fullmatch(r"policy_\d{6}\.uavw", f)):
            kept = int(old[7:13])
            snapshot = self.cfg.snapshot_every > 0 and kept % self.cfg.snapshot_every == 0
            if kept <= self.version - self.cfg.keep_weight_files and not snapshot:
                os.unlink(os.path.join(self.weights_dir, old))
        self.stage_of_version[self.version] = self.curriculum.stage
        pieces = codec.split_blob(self.version, data) if self.cfg.send_blob else []
        if self._lc_pub is not None:
            channel = codec.blob_channel(self.cfg.channel_prefix)
            self._blob = [codec.seal(self._key, channel, self.session_id, codec.encode_blob_piece(p)) for p in pieces]
        self.announce = Announce(version=self.version, sha256=hashlib.sha256(data).digest(), path=path,
                                 training_step=self.training_step, default_quota=self.default_quota,
                                 quotas=dict(self.quotas), blob_size=len(data), blob_pieces=len(pieces),
                                 curriculum_stage=self.curriculum.stage,
                                 goal_radius_m=self.curriculum.goal_radius_m,
                                 mover_speed_mps=self.curriculum.mover_speed_mps)
        self._publish_blob()  # before the announce: a producer finds its pieces in when it reads it
        self._publish_announce()

    def _publish_blob(self) -> None:
        self._last_blob = self.clock()
        channel = codec.blob_channel(self.cfg.channel_prefix)
        for sealed in self._blob:
            self._lc_pub.publish(channel, sealed)

    def _publish_announce(self) -> None:
        self._last_announce = self.clock()
        if self.announce is None:
            return
        self.announce.quotas = dict(self.quotas)
        self.announce.default_quota = self.default_quota
        if self._lc_pub is None:
            return
        payload = codec.encode_announce(self.announce)
        self._lc_pub.publish(self.policy_channel, codec.seal(self._key, self.policy_channel,
                                                             self.session_id, payload))

    def _grant_quotas(self) -> None:
        """Quotas for the next version: split steps_per_update over the producers that
        delivered this version or said they wait (newcomers get the same as default)."""
        active = sorted(set(p for p, n in self.delivered.items() if n > 0) | set(self.waiting))
        n = len(active) if active else max(1, self.cfg.expected_producers)
        per = math.ceil(self.cfg.steps_per_update / n) + self.cfg.quota_margin
        self.quotas = {p: per for p in active}
        self.default_quota = per
        self.delivered = {}
        self.waiting = {}
        self._last_top_up = None
        self._train_short = False

    def quota_of(self, producer_id: int) -> int:
        return self.quotas.get(producer_id, self.default_quota)

    def _is_waiting(self, producer_id: int) -> bool:
        """Its newest status says it waits holding the quota we granted (not an older one). A
        producer may stop a few steps short of its quota (a tick of N environments does not fit)."""
        st = self.waiting.get(producer_id)
        return st is not None and st.quota >= self.quota_of(producer_id)

    def _fresh(self) -> int:
        return self.segments.fresh_steps(self.version - self.cfg.max_lag)

    def _deficit(self) -> int:
        return self.cfg.steps_per_update - self._fresh()

    def _top_up_futile(self) -> bool:
        """The last top-up of this version brought no fresh step although its producers had
        their chance (each of them waits again, or stall_timeout_s has passed): all of it was
        lost (e.g. every chunk a quota cut). Rather than ask again, train on what is in."""
        last = self._last_top_up
        fresh = self._fresh()
        if last is None or fresh != last.fresh or fresh == 0:
            return False
        if not (all(self._is_waiting(p) for p in last.producers)
                or self.clock() - last.time >= self.cfg.stall_timeout_s):
            return False
        self._train_short = True
        return True

    def _raise_quotas(self, new: Dict[int, int]) -> None:
        self.quotas.update(new)
        self._last_top_up = TopUp(self.clock(), self._fresh(), tuple(sorted(new)))
        self._publish_announce()

    def on_status(self, st: Status) -> None:
        """A producer says it used its quota of st.policy_version. If it holds less than we
        granted, our announce did not reach it: announce again. If the batch is short by more
        than the producers still stepping will deliver, raise the quotas of the waiting ones by
        the rest (plus the margin) and announce."""
        if st.policy_version != self.version:
            return  # an older version's wait: the current announce is on its way
        self.waiting[st.producer_id] = st
        if st.quota < self.quota_of(st.producer_id):
            self._publish_announce()
            return
        waiting = [p for p in self.waiting if self._is_waiting(p)]
        stepping = set(self.quotas) | set(self.delivered)
        outstanding = sum(max(0, self.quota_of(p) - self.delivered.get(p, 0)) for p in stepping - set(waiting))
        short = self._deficit() - outstanding
        if short <= 0 or not waiting or self._top_up_futile():
            return
        share = math.ceil(short / len(waiting)) + self.cfg.quota_margin
        self.top_ups += 1
        self._raise_quotas({p: max(self.quota_of(p), self.waiting[p].steps) + share for p in waiting})

    def _stall_top_up(self, deficit: int) -> None:
        """Nothing fresh arrived for stall_timeout_s and the batch is short (statuses were lost
        as well, or a producer died): raise the quota of every producer known for this version
        (granted a quota, delivered, or said it waits) by its share of the deficit plus the
        margin, and announce again. With no producer known there is nobody to top up: the
        repeated announce is all a newcomer needs."""
        known = set(self.quotas) | set(self.delivered) | set(self.waiting)
        if not known or self._top_up_futile():
            return
        inc = math.ceil(deficit / len(known)) + self.cfg.quota_margin
        self.stall_top_ups += 1
        self._raise_quotas({p: self.quota_of(p) + inc for p in known})

    # ----- data -----
    def feed(self, items: List[Tuple[Chunk, bool]]) -> None:
        """Accepted chunks in arrival order with their freshness (what intake.drain returns)."""
        for chunk, fresh in items:
            key = (chunk.producer_id, chunk.run_id, chunk.episode_id)
            joined = self.segments.add(chunk, fresh)
            if self.cfg.reward_scale:
                self.scaler.observe(key, chunk.reward, chunk.ends_episode)
            if joined:
                self.delivered[chunk.producer_id] = self.delivered.get(chunk.producer_id, 0) + chunk.n
                self._last_progress = self.clock()
        for k in self.segments.expire():
            self.scaler.forget(k)
        for ep in self.segments.pop_finished():
            self.episodes_total += 1
            self._episodes_since.append(ep)
            stage = self.stage_of_version.get(ep.policy_version, self.curriculum.stage)
            self.curriculum.observe(ep.success, stage)
            self.log.log_episode(ep, self.update_index, self.clock() - self.t0, stage)

    def ready(self) -> bool:
        if self._train_short:
            return True
        fresh = self._fresh()
        if fresh < self.cfg.steps_per_update:
            self._reached_at = None
            return False
        now = self.clock()
        if self._reached_at is None:
            self._reached_at = now
        all_in = bool(self.quotas) and all(self.delivered.get(p, 0) >= q or self._is_waiting(p)
                                           for p, q in self.quotas.items())
        return all_in or now - self._reached_at >= self.cfg.quota_grace_s

    def poll(self) -> Optional[UpdateResult]:
        """One turn: intake -> segments -> maybe an update. Never blocks for long."""
        if self.intake is not None:
            statuses = self.intake.take_statuses()  # first: their chunks are then all queued
            self.feed(self.intake.drain(self.version, self.cfg.max_lag))
            for st in statuses:
                self.on_status(st)
        now = self.clock()
        if now - self._last_progress > self.cfg.stall_timeout_s:
            deficit = self._deficit()
            if deficit > 0:
                self._stall_top_up(deficit)
            self._last_progress = now
        if self.ready():
            return self.update()
        if self._blob and now - self._last_blob >= self.cfg.blob_period_s:
            self._publish_blob()
        if now - self._last_announce >= self.cfg.announce_period_s:
            self._publish_announce()
        return None

    # ----- the update -----
    def update(self) -> UpdateResult:
        """Producers wait from here to the announce (inside _export): that part runs on
        update_threads compute threads, the rest (checkpoint, intake) on one."""
        t_start = self.clock()
        phase = {"batch_s": time.perf_counter()}
        with compute_threads(self.cfg.update_threads):
            segments = self.segments.take(self.version - self.cfg.max_lag)
            batch = build_batch(segments, self.model, self.scaler if self.cfg.reward_scale else None, self.cfg.ppo)
            phase["batch_s"] = time.perf_counter() - phase["batch_s"]
            if self.cfg.ppo.anneal_lr:
                left = max(0.0, 1.0 - self.training_step / self.cfg.total_steps)
                self.updater.set_learning_rate(self.cfg.ppo.learning_rate * left)
            stats = self.updater.update(batch, self.version,
                                        critic_only=self.update_index < self.cfg.ppo.critic_warmup_updates)
            if self.cfg.obs_norm:
                self._update_obs_norm(batch.obs[batch.valid].numpy())
            lag = int(self.version - batch.version[batch.valid].min()) if bool(batch.valid.any()) else 0
            self.version += 1
            self.training_step += stats.steps
            self.update_index += 1
            self.short_batches += int(self._train_short)
            self._grant_quotas()
            if self.curriculum.maybe_advance():  # the new version is announced with the new stage
                print(f"[ppo_trainer] curriculum: stage {self.curriculum.stage}, goal radius "
                      f"{self.curriculum.goal_radius_m} m, mover speed {self.curriculum.mover_speed_mps} m/s, "
                      f"from update {self.update_index}", flush=True)
            phase["export_s"] = time.perf_counter()
            self._export()
            phase["export_s"] = time.perf_counter() - phase["export_s"]
        # The row goes into the checkpoint too (its checkpoint_s unknown yet, update_s without
        # it): a kill between the two leaves a resumable run whose log has no hole.
        row = self._update_row(stats, self.clock() - t_start, lag)
        row.update(phase, checkpoint_s=float("nan"))
        self._last_row = dict(row)
        t_checkpoint = time.perf_counter()
        if self.update_index % self.cfg.checkpoint_every == 0:
            self.save_checkpoint()
        row["checkpoint_s"] = time.perf_counter() - t_checkpoint
        row["update_s"] = self.clock() - t_start
        row["steps_per_s"] = stats.steps / row["update_s"] if row["update_s"] > 0 else float("nan")
        self.log.log_update(row)
        self._reached_at = None
        self._last_progress = self.clock()
        return UpdateResult(self.update_index, self.version, self.training_step, stats, row)

    def _update_obs_norm(self, obs: np.ndarray) -> None:
        self.obs_rms.update(obs)
        with torch.no_grad():
            self.model.obs_mean.copy_(torch.as_tensor(self.obs_rms.mean, dtype=torch.float32))
            std = np.maximum(np.sqrt(self.obs_rms.var), self.cfg.obs_norm_min_std)
            self.model.obs_std.copy_(torch.as_tensor(std, dtype=torch.float32))

    def counters(self) -> IntakeCounters:
        return self.intake.counters() if self.intake is not None else IntakeCounters()

    def _update_row(self, st: UpdateStats, update_s: float, lag: int) -> Dict[str, Any]:
        k = self.counters()
        sc = self.segments.counters
        row: Dict[str, Any] = {
            "update": self.update_index, "policy_version": self.version, "training_step": self.training_step,
            "wall_s": self.clock() - self.t0, "batch_steps": st.steps, "train_steps": st.train_steps,
            "sequences": st.sequences, "minibatches": st.minibatches, "update_s": update_s,
            "steps_per_s": st.steps / update_s if update_s > 0 else float("nan"),
            "curriculum_stage": self.curriculum.stage, "goal_radius_m": self.curriculum.goal_radius_m,
            "mover_speed_mps": self.curriculum.mover_speed_mps,
            "stage_success_rate": self.curriculum.success_rate(),
            "reward_std": self.scaler.std, "learning_rate": self.updater.learning_rate, "max_lag": lag, "producers": len(k.producers),
            "received": k.total("received"), "lost": k.total("lost"), "duplicates": k.total("duplicates"),
            "stale": k.total("stale"), "restarts": k.total("restarts"),
            "bad_tag": k.unattributed.bad_tag, "decode_failures": k.unattributed.decode_failures,
            "wrong_session": k.unattributed.wrong_session, "overflow": k.unattributed.overflow,
            "context_gaps": sc.context_gaps, "episode_gaps": sc.episode_gaps, "timeouts": sc.timeouts,
            "lost_by_producer": " ".join(f"{p}:{c.lost}" for p, c in sorted(k.producers.items())),
            "statuses": k.total("statuses"), "top_ups": self.top_ups, "stall_top_ups": self.stall_top_ups,
            "short_batches": self.short_batches,
        }
        row.update({f: getattr(st, f) for f in ("policy_loss", "value_loss", "entropy", "approx_kl", "clipfrac",
                                                "explained_variance", "gate_mean", "grad_norm",
                                                "max_log_prob_diff", "max_value_diff", "check_s", "epochs_s")})
        row.update(episode_summary(self._episodes_since))
        self._episodes_since = []
        return row

    # ----- lifecycle -----
    def start(self) -> None:
        if self.intake is not None:
            self.intake.start()
        self._publish_announce()

    def close(self) -> None:
        if self.intake is not None:
            self.intake.stop()
        self.log.close()

    def run(self, max_updates: Optional[int] = None, should_stop: Callable[[], bool] = lambda: False,
            on_update: Optional[Callable[[UpdateResult], None]] = None) -> None:
        """Loops poll() until total_steps (or max_updates) or should_stop(); a tqdm bar shows
        steps, updates, steps/s and the success rate."""
        bar = None
        if self.cfg.progress_bar:
            from tqdm import tqdm
            bar = tqdm(total=self.cfg.total_steps, initial=self.training_step, unit="step", dynamic_ncols=True)
        done = 0
        self.start()
        try:
            while self.training_step < self.cfg.total_steps and not should_stop():
                if max_updates is not None and done >= max_updates:
                    break
                r = self.poll()
                if r is None:
                    time.sleep(0.005)
                    continue
                done += 1
                if bar is not None:
                    bar.update(r.stats.steps)
                    bar.set_postfix(update=r.update, v=r.policy_version, sps=f"{r.row['steps_per_s']:.0f}",
                                    success=f"{r.row['success_rate']:.2f}", dlogp=f"{r.stats.max_log_prob_diff:.1e}")
                if on_update is not None:
                    on_update(r)
        finally:
            if bar is not None:
                bar.close()


class StopSignals:
    """SIGINT and SIGTERM ask the loop to stop after the update in progress (`requested`); a
    second one raises KeyboardInterrupt at once. Restores the previous handlers on exit."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested: Optional[str] = None
        self._previous: Dict[int, Any] = {}

    def _on_signal(self, signum: int, _frame: Any) -> None:
        if self.requested is not None:
            raise KeyboardInterrupt
        self.requested = signal.Signals(signum).name

    def __enter__(self) -> "StopSignals":
        for s in self.SIGNALS:
            self._previous[s] = signal.signal(s, self._on_signal)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, h in self._previous.items():
            signal.signal(s, h)


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=None, help="trainer YAML (src/ppo_trainer/config/trainer.yaml)")
    p.add_argument("--out", default=None, help="output directory (weights/, logs/, checkpoint.pt)")
    p.add_argument("--variant", choices=VARIANTS, default=None)
    p.add_argument("--fusion", default=None)
    p.add_argument("--steps", type=int, default=None, help="total training steps")
    p.add_argument("--lcm-url", default=None,
                   help="LCM URL (default: the config's lcm_url; without --config $UAVNAV_LCM_URL if set)")
    p.add_argument("--prefix", default=None, help="LCM channel prefix")
    p.add_argument("--init-weights", default=None, help="weight file a fresh run starts from (fine-tuning)")
    p.add_argument("--key-file", default=None)
    p.add_argument("--seed", type=int, default=None, help="torch/numpy seed (network init, minibatches)")
    p.add_argument("--max-updates", type=int, default=None)
    p.add_argument("--no-resume", action="store_true")
    args = p.parse_args(argv)
    try:
        cfg = TrainerConfig.from_yaml(args.config) if args.config else TrainerConfig()
        if os.environ.get("UAVNAV_LCM_URL") and args.config is None:
            cfg.lcm_url = os.environ["UAVNAV_LCM_URL"]
        for name, value in (("out_dir", args.out), ("variant", args.variant), ("fusion", args.fusion),
                            ("total_steps", args.steps), ("lcm_url", args.lcm_url), ("channel_prefix", args.prefix),
                            ("key_file", args.key_file), ("seed", args.seed), ("init_weights", args.init_weights)):
            if value is not None:
                setattr(cfg, name, value)
        if args.no_resume:
            cfg.resume = False
        trainer = Trainer(cfg)
    except (OSError, ValueError) as err:  # a bad config, init file or checkpoint: nothing is overwritten
        print(f"ppo_trainer: {err}", file=sys.stderr)
        return 2
    print(f"[ppo_trainer] variant {cfg.variant} fusion {trainer.model.config.fusion}; weights -> "
          f"{os.path.abspath(trainer.weights_dir)}, checkpoint -> {os.path.abspath(trainer.checkpoint_path)}, "
          f"logs -> {os.path.abspath(trainer.log_dir)}; LCM {cfg.lcm_url} channels "
          f"{codec.rollout_channel(cfg.channel_prefix)} / {trainer.policy_channel} / "
          f"{codec.status_channel(cfg.channel_prefix)}; "
          f"{'resumed at update ' + str(trainer.update_index) if trainer.resumed else 'fresh start'}", flush=True)
    with StopSignals() as stop:
        try:
            trainer.run(args.max_updates, should_stop=lambda: stop.requested is not None)
            if stop.requested is not None:
                trainer.save_checkpoint()
                print(f"[ppo_trainer] {stop.requested}: stopped at update {trainer.update_index}, "
                      f"version {trainer.version}, {trainer.training_step} steps; checkpoint written", flush=True)
        except KeyboardInterrupt:
            print("[ppo_trainer] interrupted during an update; the last checkpoint stands", flush=True)
        finally:
            trainer.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

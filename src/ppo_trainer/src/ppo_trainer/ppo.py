"""The PPO update (paper 3.6-3.7, Table 1) on sequences cut from segments.

Read top to bottom: `build_batch` turns segments into padded sequences of up to 128 steps,
each starting at a chunk boundary with the producer's stored LSTM state and, for Transformer
variants, the n_layers*(W-1) observations before it as context; GAE runs per segment on
scaled rewards. `PPOUpdater.update` first checks that the trainer's log-probabilities of the
stored actions equal the producers' (reported, never silently ignored), then runs 4 epochs of
minibatches of 4 sequences x 128 steps with the clipped objective. The context's keys/values
are recomputed for every minibatch with the current weights, without gradient.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields
from typing import Dict, List, Optional, Tuple

import numpy as np
import torch
from torch import Tensor

from ppo_trainer.gae import gae
from ppo_trainer.model import PolicyConfig, PolicyNet, TransformerContext, entropy, log_prob
from ppo_trainer.reward_scale import RewardScaler
from ppo_trainer.lcm_codec import Chunk
from ppo_trainer.segments import Segment


@dataclass
class PPOConfig:
    gamma: float = 0.99
    gae_lambda: float = 0.95
    epochs: int = 4
    seq_len: int = 128
    seqs_per_minibatch: int = 4
    clip_coef: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    learning_rate: float = 3e-4
    # Linear decay of the learning rate to 0 at the run's total_steps (CleanRL's anneal_lr):
    # at a constant rate the last weights are a snapshot of a policy still moving by PPO's
    # full trust-region step every update (docs/training.md).
    anneal_lr: bool = False
    adam_eps: float = 1e-5
    norm_adv: bool = True
    clip_vloss: bool = False
    # Transformer context of each sequence: "minibatch" recomputes it before every gradient
    # step with the current weights; "update" computes it once with the update-start weights
    # and reuses it for all epochs (stale after the first step, like stored LSTM states).
    context_refresh: str = "minibatch"
    # Fill rows with several episode-initial pieces (see _pack) instead of one piece per row.
    pack_sequences: bool = True
    # Sequences per no-grad forward in the log-prob check.
    check_batch: int = 16
    # The first this many updates of a run fit the value head alone (the rest of the model is
    # held): a fine-tune from a cloned file starts with a value head that was never fitted to
    # its features, and its advantages would steer the first policy updates at random.
    critic_warmup_updates: int = 0

    def __post_init__(self) -> None:
        if self.context_refresh not in ("minibatch", "update"):
            raise ValueError(f"context_refresh must be 'minibatch' or 'update', got {self.context_refresh!r}")
        if self.critic_warmup_updates < 0:
            raise ValueError(f"critic_warmup_updates must be >= 0, got {self.critic_warmup_updates}")


@dataclass
class SequenceBatch:
    """S padded sequences of L steps. `valid` marks real steps, `train` those with an
    advantage (a last step without a known bootstrap is valid but not trained on)."""
    obs: Tensor  # (S, L, obs_dim)
    u: Tensor  # (S, L, act_dim)
    old_log_prob: Tensor  # (S, L)
    old_value: Tensor  # (S, L)
    advantages: Tensor  # (S, L)
    returns: Tensor  # (S, L)
    valid: Tensor  # (S, L) bool
    train: Tensor  # (S, L) bool
    starts: Tensor  # (S, L) bool: the producer's memory starts at this step
    steps: Tensor  # (S, L) long: step index since the memory start (pe row)
    h0: Optional[Tensor]  # (1, S, H)
    c0: Optional[Tensor]
    ctx_obs: Optional[Tensor]  # (S, C, obs_dim), C = n_layers * (W - 1)
    ctx_starts: Optional[Tensor]  # (S, C) bool
    ctx_steps: Optional[Tensor]  # (S, C) long
    version: Tensor  # (S, L) long: policy version that produced the step (-1: padding)

    @property
    def n_sequences(self) -> int:
        return int(self.obs.shape[0])

    def rows(self, idx: Tensor) -> "SequenceBatch":
        def pick(name: str, t: Optional[Tensor]) -> Optional[Tensor]:
            if t is None:
                return None
            return t[:, idx] if name in ("h0", "c0") else t[idx]
        return SequenceBatch(**{f.name: pick(f.name, getattr(self, f.name)) for f in fields(self)})


@dataclass
class UpdateStats:
    max_log_prob_diff: float = 0.0
    max_value_diff: float = 0.0
    policy_loss: float = 0.0
    value_loss: float = 0.0
    entropy: float = 0.0
    approx_kl: float = 0.0
    clipfrac: float = 0.0
    explained_variance: float = 0.0
    gate_mean: float = float("nan")
    grad_norm: float = 0.0
    sequences: int = 0
    steps: int = 0
    train_steps: int = 0
    minibatches: int = 0
    # wall clock: the log-prob check, the epochs, and the epochs' parts summed over minibatches
    check_s: float = 0.0
    epochs_s: float = 0.0
    context_s: float = 0.0
    forward_s: float = 0.0  # model, log-probs and loss
    backward_s: float = 0.0
    optimizer_s: float = 0.0  # gradient clipping and Adam

    def to_dict(self) -> Dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def context_length(model: PolicyNet) -> int:
    c = model.config
    return c.n_layers * (c.window - 1) if c.has_transformer else 0


def _split_chunks(seg: Segment, seq_len: int) -> List[Tuple[int, int]]:
    """Chunk index ranges [a, b) of at most seq_len steps each, in order."""
    groups, start, total = [], 0, 0
    for i, c in enumerate(seg.chunks):
        if total + c.n > seq_len and i > start:
            groups.append((start, i))
            start, total = i, 0
        total += c.n
    groups.append((start, len(seg.chunks)))
    return groups


@dataclass
class _Piece:
    """Up to seq_len consecutive steps of one segment, starting at a chunk boundary."""
    seg: Segment
    chunks: List[Chunk]
    offset: int  # steps of the segment before this piece
    n: int
    n_train: int  # trainable steps of the whole segment
    adv: np.ndarray
    ret: np.ndarray
    all_obs: np.ndarray  # segment context + observations

    @property
    def starts_memory(self) -> bool:
        """Needs neither a stored LSTM state nor context: may follow another piece in a row."""
        return self.chunks[0].first_step == self.chunks[0].memory_start


def _pack(pieces: List[_Piece], seq_len: int, pack: bool) -> List[List[_Piece]]:
    """Rows of at most seq_len steps. A piece that continues a memory (stored LSTM state,
    context) must open its row; with pack, pieces that start a memory (an episode's first
    step) then fill the rows' free space first-fit decreasing, since the model resets its LSTM
    state and separates attention there."""
    if not pack:
        return [[p] for p in pieces]
    rows = [[p] for p in pieces if not p.starts_memory]
    room = [seq_len - r[0].n for r in rows]
    for p in sorted((p for p in pieces if p.starts_memory), key=lambda p: -p.n):
        for i, free in enumerate(room):
            if free >= p.n:
                rows[i].append(p)
                room[i] -= p.n
                break
        else:
            rows.append([p])
            room.append(seq_len - p.n)
    return rows


def _advantages(seg: Segment, scaler: Optional[RewardScaler], cfg: PPOConfig) -> Tuple[np.ndarray, np.ndarray]:
    """GAE advantages and returns of the segment's trainable steps from scaled rewards (0 after them)."""
    rewards = seg.concat("reward")
    if scaler is not None:
        rewards = scaler.scale(rewards)
    values = seg.concat("value")
    n_train = seg.trainable_steps
    bootstrap = seg.bootstrap_value if n_train == seg.length else float(values[-1])
    adv = np.zeros(seg.length, np.float32)
    ret = np.zeros(seg.length, np.float32)
    adv[:n_train], ret[:n_train] = gae(rewards[:n_train], values[:n_train], bootstrap,
                                       seg.terminated, cfg.gamma, cfg.gae_lambda)
    return adv, ret


def _pieces(seg: Segment, scaler: Optional[RewardScaler], cfg: PPOConfig) -> List[_Piece]:
    adv, ret = _advantages(seg, scaler, cfg)
    all_obs = np.concatenate([seg.context_obs, seg.concat("obs")], axis=0)
    pieces, offset = [], 0
    for a, b in _split_chunks(seg, cfg.seq_len):
        chunks = seg.chunks[a:b]
        n = sum(c.n for c in chunks)
        pieces.append(_Piece(seg, chunks, offset, n, seg.trainable_steps, adv, ret, all_obs))
        offset += n
    return pieces


def _empty_rows(n_rows: int, seq_len: int, context_len: int, mc: PolicyConfig) -> Dict[str, Optional[np.ndarray]]:
    """SequenceBatch's fields as zeroed arrays (version -1: padding); h0/c0 as (S, H)."""
    S, L, C = n_rows, seq_len, context_len
    lstm = (S, mc.lstm_hidden) if mc.has_lstm else None
    return {
        "obs": np.zeros((S, L, mc.obs_dim), np.float32), "u": np.zeros((S, L, mc.act_dim), np.float32),
        "old_log_prob": np.zeros((S, L), np.float32), "old_value": np.zeros((S, L), np.float32),
        "advantages": np.zeros((S, L), np.float32), "returns": np.zeros((S, L), np.float32),
        "valid": np.zeros((S, L), bool), "train": np.zeros((S, L), bool),
        "starts": np.zeros((S, L), bool), "steps": np.zeros((S, L), np.int64),
        "h0": None if lstm is None else np.zeros(lstm, np.float32),
        "c0": None if lstm is None else np.zeros(lstm, np.float32),
        "ctx_obs": np.zeros((S, C, mc.obs_dim), np.float32) if C else None,
        "ctx_starts": np.zeros((S, C), bool) if C else None,
        "ctx_steps": np.zeros((S, C), np.int64) if C else None,
        "version": np.full((S, L), -1, np.int64),
    }


def _fill_steps(a: Dict[str, Optional[np.ndarray]], i: int, row: List[_Piece]) -> None:
    """Row i: the pieces' chunks one after another, the rest stays padding."""
    t = 0
    for p in row:
        for c in p.chunks:
            sl = slice(t, t + c.n)
            a["obs"][i, sl] = c.obs
            a["u"][i, sl] = c.u
            a["old_log_prob"][i, sl] = c.log_prob
            a["old_value"][i, sl] = c.value
            idx = np.arange(c.first_step, c.end_step)
            a["starts"][i, sl] = idx == c.memory_start
            a["steps"][i, sl] = idx - c.memory_start
            a["version"][i, sl] = c.policy_version
            t += c.n
        sl = slice(t - p.n, t)
        a["valid"][i, sl] = True
        a["train"][i, sl] = np.arange(p.offset, p.offset + p.n) < p.n_train
        a["advantages"][i, sl] = p.adv[p.offset:p.offset + p.n]
        a["returns"][i, sl] = p.ret[p.offset:p.offset + p.n]


def _fill_memory(a: Dict[str, Optional[np.ndarray]], i: int, head: _Piece, context_len: int) -> None:
    """The memory before row i, whose first piece continues one: the stored LSTM state and the
    context observations (left-padded if the memory began inside them)."""
    first = head.chunks[0]
    if a["h0"] is not None and first.lstm_h is not None:
        a["h0"][i], a["c0"][i] = first.lstm_h, first.lstm_c
    C = context_len
    if C:
        need_from = max(first.memory_start, first.first_step - C)
        k = first.first_step - need_from
        lo = need_from - head.seg.context_start
        a["ctx_obs"][i, C - k:] = head.all_obs[lo:lo + k]
        idx = np.arange(need_from, first.first_step)
        a["ctx_steps"][i, C - k:] = idx - first.memory_start
        a["ctx_starts"][i, C - k:] = idx == first.memory_start


def build_batch(segments: List[Segment], model: PolicyNet, scaler: Optional[RewardScaler],
                cfg: PPOConfig) -> SequenceBatch:
    pieces = [p for seg in segments if seg.trainable_steps > 0 for p in _pieces(seg, scaler, cfg)]
    rows = _pack(pieces, cfg.seq_len, cfg.pack_sequences)
    C = context_length(model)
    a = _empty_rows(len(rows), cfg.seq_len, C, model.config)
    for i, row in enumerate(rows):
        _fill_steps(a, i, row)
        if not row[0].starts_memory:
            _fill_memory(a, i, row[0], C)
    t = {k: None if v is None else torch.from_numpy(v) for k, v in a.items()}
    for k in ("h0", "c0"):
        t[k] = None if t[k] is None else t[k][None]  # (1, S, H), as nn.LSTM takes a state
    return SequenceBatch(**t)


def encode_contexts(model: PolicyNet, b: SequenceBatch) -> Optional[TransformerContext]:
    """The rows' Transformer context (layer inputs at the W-1 steps before each row) under the
    model's current weights, without gradient; None without a Transformer."""
    if b.ctx_obs is None:
        return None
    return model.encode_context(b.ctx_obs, b.ctx_starts, b.ctx_steps)


def forward(model: PolicyNet, b: SequenceBatch, context: Optional[TransformerContext] = None):
    """The model on a (sub)batch with its stored LSTM state and the given context (computed
    now with the current weights if None)."""
    if context is None:
        context = encode_contexts(model, b)
    state = (b.h0, b.c0) if b.h0 is not None else None
    return model(b.obs, b.starts, b.steps, state, context)


def _masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    return (x * mask).sum() / mask.sum().clamp(min=1)


@dataclass
class LossTerms:
    loss: Tensor  # what is minimised: policy_loss + vf_coef * value_loss - ent_coef * entropy
    policy_loss: Tensor
    value_loss: Tensor
    entropy: Tensor
    approx_kl: Tensor  # mean((ratio - 1) - log ratio), no gradient
    clipfrac: Tensor  # fraction of steps with |ratio - 1| > clip_coef, no gradient


def ppo_loss(new_log_prob: Tensor, old_log_prob: Tensor, advantages: Tensor, value: Tensor,
             old_value: Tensor, returns: Tensor, log_std: Tensor, mask: Tensor, cfg: PPOConfig) -> LossTerms:
    """The clipped surrogate (eq. 16), value and entropy terms (eq. 18) over the steps in mask;
    advantages are normalised over those steps when cfg.norm_adv."""
    m = mask.to(torch.float32)
    adv = advantages
    if cfg.norm_adv:
        sel = advantages[mask]
        adv = (advantages - sel.mean()) / (sel.std(unbiased=False) + 1e-8)
    # Padding carries no stored log-prob: hold its ratio at 1 so that it cannot overflow.
    logratio = torch.where(mask, new_log_prob - old_log_prob, torch.zeros_like(new_log_prob))
    ratio = logratio.exp()
    pg = torch.max(-adv * ratio, -adv * torch.clamp(ratio, 1 - cfg.clip_coef, 1 + cfg.clip_coef))
    if cfg.clip_vloss:
        v_clip = old_value + torch.clamp(value - old_value, -cfg.clip_coef, cfg.clip_coef)
        v_err = torch.max((value - returns) ** 2, (v_clip - returns) ** 2)
    else:
        v_err = (value - returns) ** 2
    policy_loss = _masked_mean(pg, m)
    value_loss = 0.5 * _masked_mean(v_err, m)
    ent = _masked_mean(entropy(log_std, tuple(new_log_prob.shape)), m)
    with torch.no_grad():
        approx_kl = _masked_mean((ratio - 1) - logratio, m)
        clipfrac = _masked_mean(((ratio - 1).abs() > cfg.clip_coef).to(torch.float32), m)
    return LossTerms(loss=policy_loss + cfg.vf_coef * value_loss - cfg.ent_coef * ent,
                     policy_loss=policy_loss, value_loss=value_loss, entropy=ent,
                     approx_kl=approx_kl, clipfrac=clipfrac)


def explained_variance(values: np.ndarray, returns: np.ndarray) -> float:
    var = float(np.var(returns))
    return float("nan") if var == 0 else 1.0 - float(np.var(returns - values)) / var


class PPOUpdater:
    def __init__(self, model: PolicyNet, cfg: PPOConfig, seed: int = 0) -> None:
        self.model = model
        self.cfg = cfg
        self.optimizer = torch.optim.Adam(model.parameters(), lr=cfg.learning_rate, eps=cfg.adam_eps)
        self.generator = torch.Generator().manual_seed(seed)

    @torch.no_grad()
    def check(self, batch: SequenceBatch, version: Optional[int] = None,
              keep_context: bool = False) -> Tuple[float, float, float, Optional[TransformerContext]]:
        """(max |log_prob_trainer - log_prob_producer|, max |value diff|, gate mean, context)
        over every valid step of the rows produced by `version` (all rows if None), with the
        weights as they are: call before any gradient step. The gate mean covers all rows;
        with keep_context the rows' contexts come back (for context_refresh "update")."""
        max_lp = max_v = 0.0
        gate_sum, gate_n = 0.0, 0
        contexts = []
        for lo in range(0, batch.n_sequences, self.cfg.check_batch):
            b = batch.rows(torch.arange(lo, min(lo + self.cfg.check_batch, batch.n_sequences)))
            ctx = encode_contexts(self.model, b)
            if keep_context and ctx is not None:
                contexts.append(ctx)
            out = forward(self.model, b, ctx)
            lp = log_prob(out.mean, out.log_std, b.u)
            mine = b.valid if version is None else b.valid & (b.version == version)
            if bool(mine.any()):
                max_lp = max(max_lp, float((lp - b.old_log_prob).abs()[mine].max()))
                max_v = max(max_v, float((out.value - b.old_value).abs()[mine].max()))
            if out.gate_mean is not None:
                gate_sum += float(out.gate_mean[b.valid].sum())
                gate_n += int(b.valid.sum())
        context = None
        if contexts:
            context = TransformerContext(layer_inputs=torch.cat([c.layer_inputs for c in contexts], dim=1),
                                         starts=torch.cat([c.starts for c in contexts], dim=0))
        return max_lp, max_v, gate_sum / gate_n if gate_n else float("nan"), context

    def update(self, batch: SequenceBatch, version: Optional[int] = None, critic_only: bool = False) -> UpdateStats:
        """One PPO update; `version` is the weights' policy version for the log-prob check.
        critic_only: only the value head learns, from the value loss (PPOConfig.critic_warmup_updates)."""
        cfg = self.cfg
        st = UpdateStats(sequences=batch.n_sequences, steps=int(batch.valid.sum()),
                         train_steps=int(batch.train.sum()))
        self.model.train()
        cached = cfg.context_refresh == "update"
        t0 = time.perf_counter()
        st.max_log_prob_diff, st.max_value_diff, st.gate_mean, context = self.check(batch, version, cached)
        t1 = time.perf_counter()
        st.check_s = t1 - t0
        tr = batch.train
        st.explained_variance = explained_variance(batch.old_value[tr].numpy(), batch.returns[tr].numpy())
        sums: Dict[str, float] = {"pg": 0.0, "v": 0.0, "ent": 0.0, "kl": 0.0, "clip": 0.0, "gn": 0.0}
        n_mb = 0
        for _ in range(cfg.epochs):
            perm = torch.randperm(batch.n_sequences, generator=self.generator)
            for lo in range(0, batch.n_sequences, cfg.seqs_per_minibatch):
                b = batch.rows(perm[lo:lo + cfg.seqs_per_minibatch])
                if not bool(b.train.any()):
                    continue
                idx = perm[lo:lo + cfg.seqs_per_minibatch]
                t_ctx = time.perf_counter()
                if context is not None:
                    ctx = TransformerContext(layer_inputs=context.layer_inputs[:, idx], starts=context.starts[idx])
                else:
                    ctx = encode_contexts(self.model, b)
                t_fwd = time.perf_counter()
                out = forward(self.model, b, ctx)
                new_lp = log_prob(out.mean, out.log_std, b.u)
                terms = ppo_loss(new_lp, b.old_log_prob, b.advantages, out.value, b.old_value,
                                 b.returns, out.log_std, b.train, cfg)
                loss = cfg.vf_coef * terms.value_loss if critic_only else terms.loss
                t_bwd = time.perf_counter()
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                if critic_only:  # Adam leaves parameters without a gradient as they are
                    for name, p in self.model.named_parameters():
                        if not name.startswith("critic."):
                            p.grad = None
                t_opt = time.perf_counter()
                gn = torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
                self.optimizer.step()
                st.context_s += t_fwd - t_ctx
                st.forward_s += t_bwd - t_fwd
                st.backward_s += t_opt - t_bwd
                st.optimizer_s += time.perf_counter() - t_opt
                sums["pg"] += float(terms.policy_loss)
                sums["v"] += float(terms.value_loss)
                sums["ent"] += float(terms.entropy)
                sums["kl"] += float(terms.approx_kl)
                sums["clip"] += float(terms.clipfrac)
                sums["gn"] += float(gn)
                n_mb += 1
        if n_mb:
            st.policy_loss = sums["pg"] / n_mb
            st.value_loss = sums["v"] / n_mb
            st.entropy = sums["ent"] / n_mb
            st.approx_kl = sums["kl"] / n_mb
            st.clipfrac = sums["clip"] / n_mb
            st.grad_norm = sums["gn"] / n_mb
        st.minibatches = n_mb
        st.epochs_s = time.perf_counter() - t1
        return st

    def set_learning_rate(self, lr: float) -> None:
        for group in self.optimizer.param_groups:
            group["lr"] = lr

    @property
    def learning_rate(self) -> float:
        return float(self.optimizer.param_groups[0]["lr"])

    def state_dict(self) -> Dict[str, object]:
        return {"optimizer": self.optimizer.state_dict(), "generator": self.generator.get_state()}

    def load_state_dict(self, d: Dict[str, object]) -> None:
        self.optimizer.load_state_dict(d["optimizer"])
        self.generator.set_state(d["generator"])

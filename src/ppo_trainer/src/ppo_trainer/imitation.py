"""Behaviour cloning from demonstration files (docs/imitation.md): the policy's mean action is
regressed onto the expert's over whole episodes, in the full-sequence form PPO trains (memory
from step 0, as the producers fly), and the result is written as a weight file.

    python -m ppo_trainer.imitation --demos runs/dg/demos_0.bin [...] --out policy.uavw
        [--init start.uavw | --variant dual] [--epochs 20 | --steps N] [--lr 3e-4]

One CSV row per epoch (--log; the epoch column counts passes done, fractional for a last
partial pass under --steps): training and held-out loss. The held-out episodes (--holdout,
every k-th) are never trained on.
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple

import numpy as np
import torch
from tqdm import tqdm

from ppo_trainer.demos import DemoFileError, Episode, episodes, read_demos
from ppo_trainer.model import VARIANTS, PolicyConfig, PolicyNet
from ppo_trainer.observation import LIDAR_BINS
from ppo_trainer.threads import set_compute_threads
from ppo_trainer.weights import WeightFileError, load_policy, write_weight_file


@dataclass
class CloneConfig:
    epochs: int = 20
    lr: float = 3e-4
    episodes_per_batch: int = 8
    max_grad_norm: float = 0.5
    holdout_every: int = 10   # every k-th episode is held out (0: none)
    log_std: float = -1.5     # the written file's action log-std (PPO fine-tuning starts from it)
    # Steps whose label departs from the motion the observation shows weigh more: 1 + k *
    # |label - velocity|^2 over vx, vy, vz (both in limit units). A clone otherwise learns to
    # continue the motion it sees and never the decision to change it (docs/imitation.md).
    decision_weight: float = 0.0
    # Steps that led into a contact weigh more: 1 + contact_weight on the contact_window steps
    # up to and including each contact's first step. Where the student flew, the oracle's labels
    # there are the way out that the clone missed (docs/imitation.md).
    contact_weight: float = 0.0
    contact_window: int = 20
    # > 0: exactly this many gradient steps instead of `epochs` passes (passes over the data
    # repeat, reshuffled, and the last may be partial). DAgger's data grows every iteration;
    # a fixed number of steps keeps each clone's cost flat.
    steps: int = 0
    # "absolute": the absolute error instead of the squared one. Where the labels of one
    # observation split between two answers (left or right, wait or go) the squared error's
    # best fit is their mean, an answer the oracle never gives; the absolute error's is their
    # median, the more frequent answer (docs/imitation.md).
    loss: str = "squared"
    seed: int = 0


def _batch(eps: Sequence[Episode]):
    """Padded (B, T) tensors; mask True on real steps. Padding sits after each episode's end, so
    the causal memory never reads it."""
    t = max(len(e.obs) for e in eps)
    b = len(eps)
    obs = np.zeros((b, t, eps[0].obs.shape[1]), np.float32)
    target = np.zeros((b, t, eps[0].expert_u.shape[1]), np.float32)
    mask = np.zeros((b, t), bool)
    for i, e in enumerate(eps):
        n = len(e.obs)
        obs[i, :n], target[i, :n], mask[i, :n] = e.obs, e.expert_u, True
    starts = np.zeros((b, t), bool)
    starts[:, 0] = True
    steps = np.broadcast_to(np.arange(t), (b, t)).copy()
    return (torch.from_numpy(obs), torch.from_numpy(starts), torch.from_numpy(steps), torch.from_numpy(target),
            torch.from_numpy(mask))


LOSSES = ("squared", "absolute")


def contact_lead(collided: np.ndarray, window: int) -> np.ndarray:
    """True on the `window` steps up to and including each step where a contact began."""
    onsets = np.flatnonzero(collided)
    lead = np.zeros(len(collided), bool)
    for s in onsets:
        lead[max(0, s - window + 1):s + 1] = True
    return lead


def _contact_leads(eps: Sequence[Episode], t: int, window: int) -> torch.Tensor:
    lead = np.zeros((len(eps), t), bool)
    for i, e in enumerate(eps):
        if e.collided is not None:
            lead[i, :len(e.collided)] = contact_lead(e.collided, window)
    return torch.from_numpy(lead)


def clone_loss(model: PolicyNet, eps: Sequence[Episode], decision_weight: float = 0.0,
               loss: str = "squared", contact_weight: float = 0.0, contact_window: int = 0) -> torch.Tensor:
    """Weighted mean over real steps of the squared (or absolute) error of the mean action,
    summed over dimensions (weights: CloneConfig.decision_weight and contact_weight)."""
    if loss not in LOSSES:
        raise ValueError(f"unknown cloning loss '{loss}' (known: {', '.join(LOSSES)})")
    obs, starts, steps, target, mask = _batch(eps)
    mean = model(obs, starts, steps).mean
    diff = mean - target
    err = (diff ** 2 if loss == "squared" else diff.abs()).sum(-1)
    w = mask.to(err.dtype)
    if decision_weight > 0.0:
        velocity = obs[..., LIDAR_BINS:LIDAR_BINS + 3]  # body-frame velocity / action limits
        w = w * (1.0 + decision_weight * ((target[..., :3] - velocity) ** 2).sum(-1))
    if contact_weight > 0.0 and contact_window > 0:
        w = w * (1.0 + contact_weight * _contact_leads(eps, w.shape[1], contact_window).to(w.dtype))
    return (err * w).sum() / w.sum()


def split(eps: List[Episode], every: int):
    if every <= 0:
        return eps, []
    return [e for i, e in enumerate(eps) if i % every != every - 1], eps[every - 1::every]


def _batches(eps: List[Episode], size: int, rng: np.random.Generator):
    # Episodes of similar length batch together: less padding. Shuffled within and across.
    order = sorted(rng.permutation(len(eps)), key=lambda i: len(eps[i].obs) // 100)
    groups = [order[i:i + size] for i in range(0, len(order), size)]
    for g in rng.permutation(len(groups)):
        yield [eps[i] for i in groups[g]]


def evaluate_loss(model: PolicyNet, eps: List[Episode], size: int) -> float:
    if not eps:
        return math.nan
    total = steps = 0.0
    with torch.no_grad():
        for i in range(0, len(eps), size):
            part = eps[i:i + size]
            n = sum(len(e.obs) for e in part)
            total += float(clone_loss(model, part)) * n
            steps += n
    return total / steps


def clone(model: PolicyNet, eps: List[Episode], cfg: CloneConfig, log_path: Optional[str] = None,
          log_iteration: Optional[int] = None) -> dict:
    """Trains model in place; returns the last epoch's losses. With log_iteration, each CSV row
    starts with it in an iteration column (DAgger's iteration, many clones in one file)."""
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    train, held = split(eps, cfg.holdout_every)
    if not train:
        raise ValueError("no training episodes")
    if cfg.steps < 0 or cfg.epochs < 1:
        raise ValueError(f"cloning needs epochs >= 1 and steps >= 0 (got {cfg.epochs} and {cfg.steps})")
    if cfg.contact_weight < 0 or cfg.contact_window < 0:
        raise ValueError(f"cloning needs contact weight and window >= 0 (got {cfg.contact_weight} and "
                         f"{cfg.contact_window})")
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr, eps=1e-5)
    writer = None
    log_file = None
    if log_path:
        new = not os.path.exists(log_path)
        log_file = open(log_path, "a", newline="")
        writer = csv.writer(log_file)
        if new:
            writer.writerow((["iteration"] if log_iteration is not None else [])
                            + ["epoch", "train_loss", "holdout_loss", "train_episodes", "holdout_episodes", "lr"])
    lead = [log_iteration] if log_iteration is not None else []
    result = {}
    per_pass = math.ceil(len(train) / cfg.episodes_per_batch)
    total_steps = cfg.steps if cfg.steps > 0 else cfg.epochs * per_pass
    done = 0
    try:
        with tqdm(total=total_steps, desc="imitation", unit="step") as bar:
            while done < total_steps:
                # One pass over the training episodes (or the part of one that the steps leave),
                # a CSV row after each; the rate, set per pass, falls linearly to 0 as PPO's.
                lr = cfg.lr * (1.0 - done / total_steps)
                for g in opt.param_groups:
                    g["lr"] = lr
                model.train()
                total = steps = 0.0
                for part in _batches(train, cfg.episodes_per_batch, rng):
                    if done == total_steps:
                        break
                    loss = clone_loss(model, part, cfg.decision_weight, cfg.loss, cfg.contact_weight,
                                      cfg.contact_window)
                    opt.zero_grad()
                    loss.backward()
                    torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.max_grad_norm)
                    opt.step()
                    n = sum(len(e.obs) for e in part)
                    total += float(loss) * n
                    steps += n
                    done += 1
                    bar.update(1)
                model.eval()
                result = {"epoch": done / per_pass, "train_loss": total / steps,
                          "holdout_loss": evaluate_loss(model, held, cfg.episodes_per_batch)}
                if writer:
                    writer.writerow(lead + [f"{result['epoch']:g}", f"{result['train_loss']:.6f}",
                                     f"{result['holdout_loss']:.6f}", len(train), len(held), f"{lr:.3g}"])
                    log_file.flush()
    finally:
        if log_file:
            log_file.close()
    with torch.no_grad():
        model.actor_logstd.fill_(cfg.log_std)
    return result


def add_contact_args(p: argparse.ArgumentParser) -> None:
    """The contact weighting's two options, shared with ppo_trainer.dagger."""
    p.add_argument("--contact-weight", type=float, default=CloneConfig.contact_weight,
                   help="extra weight of the steps that led into a contact (0: off)")
    p.add_argument("--contact-window", type=int, default=CloneConfig.contact_window,
                   help="steps up to and including a contact's first that --contact-weight covers")


def start_model(init: Optional[str], variant: str, seed: int) -> Tuple[PolicyNet, int]:
    """The student to clone into and the training steps it already has: the weight file init
    (its header's training_step), else a fresh variant model (0)."""
    if init:
        model, wf = load_policy(init)
        return model, int(wf.header["training_step"])
    torch.manual_seed(seed)
    return PolicyNet(PolicyConfig(variant=variant)), 0


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description="Behaviour cloning from demonstration files (docs/imitation.md).")
    p.add_argument("--demos", nargs="+", required=True, help="demonstration files (rollout_worker --demo_out)")
    p.add_argument("--out", required=True, help="weight file to write (replaced atomically)")
    p.add_argument("--init", help="start from this weight file (else a fresh --variant model)")
    p.add_argument("--variant", choices=VARIANTS, default="dual")
    p.add_argument("--epochs", type=int, default=CloneConfig.epochs)
    p.add_argument("--steps", type=int, default=CloneConfig.steps,
                   help="gradient steps instead of --epochs passes (0: use --epochs)")
    p.add_argument("--lr", type=float, default=CloneConfig.lr)
    p.add_argument("--batch", type=int, default=CloneConfig.episodes_per_batch, help="episodes per gradient step")
    p.add_argument("--holdout", type=int, default=CloneConfig.holdout_every, help="hold out every k-th episode (0: none)")
    p.add_argument("--decision-weight", type=float, default=CloneConfig.decision_weight,
                   help="extra weight of steps whose label departs from the observed motion")
    p.add_argument("--loss", choices=LOSSES, default=CloneConfig.loss,
                   help="error of the mean action that training minimises (the held-out loss is always squared)")
    add_contact_args(p)
    p.add_argument("--log-std", type=float, default=CloneConfig.log_std, help="action log-std of the written file")
    p.add_argument("--seed", type=int, default=CloneConfig.seed)
    # One thread: batches of a few episodes are too small for two (2 measured 2.1x slower).
    p.add_argument("--threads", type=int, default=1, help="torch and OpenBLAS threads")
    p.add_argument("--log", help="per-epoch CSV (appended)")
    p.add_argument("--policy-version", type=int, default=0)
    args = p.parse_args(argv)
    set_compute_threads(args.threads)
    try:
        model, _ = start_model(args.init, args.variant, args.seed)
        c = model.config
        if not c.log_std_min <= args.log_std <= c.log_std_max:
            raise ValueError(f"--log-std {args.log_std} is outside [{c.log_std_min}, {c.log_std_max}]")
        eps = episodes([read_demos(f) for f in args.demos], c.obs_version)
        if not eps:
            raise ValueError("the demonstration files hold no whole episode")
        steps = sum(len(e.obs) for e in eps)
        print(f"imitation: {len(eps)} episodes, {steps} steps, expert flew {np.mean([e.expert_share for e in eps]):.0%}"
              f" of the steps; {c.variant} model", file=sys.stderr)
        res = clone(model, eps, CloneConfig(epochs=args.epochs, steps=args.steps, lr=args.lr, episodes_per_batch=args.batch,
                                            holdout_every=args.holdout, log_std=args.log_std,
                                            decision_weight=args.decision_weight, loss=args.loss,
                                            contact_weight=args.contact_weight, contact_window=args.contact_window,
                                            seed=args.seed),
                    args.log)
        sha = write_weight_file(args.out, model, policy_version=args.policy_version, training_step=steps)
    except (DemoFileError, WeightFileError, ValueError, OSError) as err:
        print(f"imitation: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.out}: train loss {res['train_loss']:.4f}, held-out {res['holdout_loss']:.4f}, sha256 {sha}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""DAgger from the privileged oracle (docs/imitation.md): each iteration the current student
flies fixed episodes through the rollout worker while the oracle labels every step (a step flies
the oracle's action with probability `share`, else the student's mean), the labelled steps join
the data set, and the student is cloned again on all of it (ppo_trainer.imitation).

    python -m ppo_trainer.dagger --run runs/dagger [--config dagger.yaml] [--init start.uavw | --variant dual]
        [--iterations 5] [--shares 1,0.5,0.25,0] [--epochs 3,2 | --clone-steps N] [--episodes 96]
        [--layouts 0-11,200-399] [--loss squared|absolute] [--step-budget 3000000]

One row per iteration in RUN/dagger.csv (the share, the flown episodes' success and collisions,
data size, losses); the student after iteration k is RUN/policy_k.uavw, the last one also
RUN/policy_final.uavw. A run directory that already holds policy_k.uavw resumes after it.
With --step-budget the run stops once its environment steps (the start file's training steps
and every labelled step flown) reach the budget; the last iteration's flights are cut to fit.
"""

from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np

from ppo_trainer.demos import DemoFileError, Episode, episodes, read_demos
from ppo_trainer.evaluate import EvaluationError, find_worker, read_episodes_csv
from ppo_trainer.imitation import LOSSES, CloneConfig, add_contact_args, clone, start_model
from ppo_trainer.model import VARIANTS
from ppo_trainer.threads import set_compute_threads
from ppo_trainer.weights import WeightFileError, load_policy, write_weight_file

LOG_COLUMNS = ("iteration", "share", "episodes", "success", "success_static", "success_movers",
               "collisions_per_episode", "data_episodes", "data_steps", "train_loss", "holdout_loss", "collect_s", "clone_s")
# Simulator seeds of iteration k, worker w: seed * 1e7 + k * 1e5 + w * 1e4 + j (j < 1e4): apart
# from the evaluation's seed * 1e6 + j for every seed this run could be given.
SEED_BASE, ITER_STRIDE, WORKER_STRIDE = 10_000_000, 100_000, 10_000


def _rate(flags: List[bool]) -> float:
    return float(np.mean(flags)) if flags else float("nan")


def plot(run: str) -> None:
    """RUN/dagger.png: the flown episodes' success per iteration (static and with movers, the
    oracle's share beside them) and the cloning losses per epoch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(os.path.join(run, "dagger.csv")) as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(run, "imitation.csv")) as f:
        epochs = list(csv.DictReader(f))
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    it = [int(r["iteration"]) for r in rows]
    for key, label in (("success_static", "static"), ("success_movers", "with movers"), ("share", "oracle share")):
        a.plot(it, [100 * float(r[key]) for r in rows], "o-" if key != "share" else "k:", label=label)
    a.set(xlabel="DAgger iteration (flown by the previous iteration's student)", ylabel="%", ylim=(0, 102),
          title="flown episodes")
    a.legend()
    x = np.arange(len(epochs))
    b.plot(x, [float(e["train_loss"]) for e in epochs], label="training (as weighted in cloning)")
    b.plot(x, [float(e["holdout_loss"]) for e in epochs], label="held out")
    b.set(xlabel="cloning epoch (all iterations)", ylabel="squared error of the mean action", title="cloning")
    b.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(run, "dagger.png"), dpi=100)
    plt.close(fig)


def collect(student: str, run: str, k: int, share: float, args: argparse.Namespace,
            max_steps_per_worker: int = 0) -> List[str]:
    """Flies the iteration's episodes in args.workers parallel workers, each stopping after
    max_steps_per_worker steps when that is > 0 (the last episodes may then be cut); returns
    their demo files."""
    worker = find_worker()
    procs, demos = [], []
    per = [args.episodes // args.workers + (w < args.episodes % args.workers) for w in range(args.workers)]
    for w, n in enumerate(per):
        if n == 0:
            continue
        demo = os.path.join(run, f"demos_{k}_{w}.bin")
        cmd = [worker, f"--weights={student}", "--deterministic", f"--episodes={n}", f"--layouts={args.layouts}",
               f"--seed={args.seed * SEED_BASE + k * ITER_STRIDE + w * WORKER_STRIDE}", f"--num_envs={args.envs}",
               "--expert=oracle", f"--expert_share={share}", f"--expert_noise={args.noise}",
               f"--demo_out={demo}.tmp",
               f"--episodes_csv={os.path.join(run, f'episodes_{k}_{w}.csv')}", "--status_period_s=0",
               f"--producer_id={w + 1}"] + list(args.worker_arg)
        if max_steps_per_worker > 0:
            cmd.append(f"--max_steps={max_steps_per_worker}")
        procs.append((subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True), demo))
    for proc, demo in procs:
        _, err = proc.communicate()
        cut = proc.returncode == 3 and max_steps_per_worker > 0  # exit 3: stopped before its last episode
        if proc.returncode != 0 and not cut:
            why = [line for line in err.splitlines() if line.startswith("rollout_worker:")]
            raise EvaluationError(why[-1] if why else f"rollout_worker exited {proc.returncode}")
        os.replace(demo + ".tmp", demo)  # only a complete collection counts on resume
        demos.append(demo)
    return demos


def _all_episodes(run: str, by_file: Dict[str, List[Episode]], obs_version: int) -> List[Episode]:
    """Every demonstration file's episodes in the run, in file order; a file is read once and
    kept in by_file (an earlier iteration's, or a resumed run's)."""
    files = sorted(os.path.join(run, f) for f in os.listdir(run) if f.startswith("demos_") and f.endswith(".bin"))
    for f in files:
        if f not in by_file:
            by_file[f] = episodes([read_demos(f)], obs_version)
    return [e for f in files for e in by_file[f]]


def read_config(path: str, p: argparse.ArgumentParser) -> Dict[str, Any]:
    """A YAML mapping of this command's options (`decision-weight` or `decision_weight`; lists
    for the shares and epochs), to be set as the parser's defaults: flags given still win."""
    import yaml

    with open(path) as f:
        try:
            cfg = yaml.safe_load(f) or {}
        except yaml.YAMLError as err:
            raise ValueError(f"{path}: not YAML ({err})") from None
    if not isinstance(cfg, dict):
        raise ValueError(f"{path}: expected a mapping of dagger options")
    dests = {a.dest for a in p._actions} - {"help", "config", "run"}
    out: Dict[str, Any] = {}
    for key, value in cfg.items():
        dest = str(key).replace("-", "_")
        if dest not in dests:
            raise ValueError(f"{path}: unknown dagger option '{key}' (known: {', '.join(sorted(dests))})")
        out[dest] = ",".join(str(v) for v in value) if isinstance(value, list) else value
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description="DAgger from the privileged oracle (docs/imitation.md).")
    p.add_argument("--run", required=True, help="run directory (created; resumed when it holds policy_k files)")
    p.add_argument("--config", help="YAML of these options (src/ppo_trainer/config/dagger_recipe.yaml); flags win")
    p.add_argument("--init", help="the first student (else a fresh --variant model)")
    p.add_argument("--variant", choices=VARIANTS, default="dual")
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--shares", default="1,0.5,0.25,0", help="oracle share per iteration; the last repeats")
    p.add_argument("--episodes", type=int, default=96, help="episodes flown per iteration")
    p.add_argument("--noise", type=float, default=0.0,
                   help="standard deviation of the noise on the oracle's flown actions (DART; labels stay clean)")
    p.add_argument("--layouts", default="0-11,200-399")
    p.add_argument("--epochs", default="10", help="cloning epochs over all data per iteration; the last repeats")
    p.add_argument("--clone-steps", type=int, default=0,
                   help="gradient steps per iteration's clone instead of --epochs passes (0: --epochs)")
    p.add_argument("--lr", type=float, default=CloneConfig.lr)
    p.add_argument("--batch", type=int, default=CloneConfig.episodes_per_batch, help="episodes per gradient step")
    p.add_argument("--decision-weight", type=float, default=CloneConfig.decision_weight,
                   help="extra weight of steps whose label departs from the observed motion (imitation)")
    p.add_argument("--loss", choices=LOSSES, default=CloneConfig.loss,
                   help="cloning error, squared or absolute (imitation; held-out loss always squared)")
    add_contact_args(p)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--step-budget", type=int, default=0,
                   help="environment steps in all, the start file's training steps included (0: no limit)")
    p.add_argument("--workers", type=int, default=2, help="parallel rollout workers")
    p.add_argument("--envs", type=int, default=8, help="environments per worker")
    # One thread: a clone's batches (4 episodes) are too small for two; 2 measured 2.1x slower.
    p.add_argument("--threads", type=int, default=1, help="torch and OpenBLAS threads while cloning")
    p.add_argument("--worker-arg", action="append", default=[], help="extra rollout_worker flag (repeatable)")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    p = build_parser()
    config = p.parse_known_args(argv)[0].config
    if config:
        try:
            p.set_defaults(**read_config(config, p))
        except (OSError, ValueError) as err:
            print(f"dagger: {err}", file=sys.stderr)
            return 2
    args = p.parse_args(argv)
    try:
        shares = [float(x) for x in args.shares.split(",")]
        epochs = [int(x) for x in args.epochs.split(",")]
    except ValueError:
        p.error("--shares and --epochs must be comma-separated numbers")
    if not all(0.0 <= s <= 1.0 for s in shares) or not all(e >= 1 for e in epochs) or args.iterations < 1 \
            or args.workers < 1 or args.step_budget < 0 or args.clone_steps < 0 \
            or args.contact_weight < 0 or args.contact_window < 0:
        p.error("--shares must be numbers in [0, 1]; --epochs, --iterations and --workers >= 1; "
                "--step-budget, --clone-steps, --contact-weight and --contact-window >= 0")
    set_compute_threads(args.threads)
    run = args.run
    os.makedirs(run, exist_ok=True)
    log_path = os.path.join(run, "dagger.csv")
    try:
        model, init_steps = start_model(args.init, args.variant, args.seed)
        start = 0
        while os.path.exists(os.path.join(run, f"policy_{start}.uavw")):
            start += 1
        student = os.path.join(run, "policy_init.uavw")
        if start == 0:
            write_weight_file(student, model, training_step=init_steps)
        else:
            student = os.path.join(run, f"policy_{start - 1}.uavw")
            model, _ = load_policy(student)
            print(f"dagger: resuming after iteration {start - 1}", file=sys.stderr)
        if start == 0:  # a fresh run: no log rows of an earlier, unfinished one
            for path in (log_path, os.path.join(run, "imitation.csv")):
                if os.path.exists(path):
                    os.remove(path)
        by_file: Dict[str, List[Episode]] = {}  # every demonstration file's episodes, once read
        for k in range(start, args.iterations):
            share = shares[min(k, len(shares) - 1)]
            per_worker = 0
            if args.step_budget:
                # A worker stops at its first tick at or past max_steps; a tick adds at most
                # `envs` steps, so the per-worker cap leaves room for one tick.
                spent = init_steps + sum(len(e.obs) for e in _all_episodes(run, by_file, model.config.obs_version))
                per_worker = (args.step_budget - spent) // args.workers - (args.envs - 1)
                if per_worker <= 0:
                    print(f"dagger: step budget spent ({spent} of {args.step_budget} steps) before iteration {k}",
                          file=sys.stderr)
                    break
            t0 = time.monotonic()
            flown_files = collect(student, run, k, share, args, per_worker)
            for f in flown_files:
                by_file[f] = episodes([read_demos(f)], model.config.obs_version)
            flown_eps = [e for f in flown_files for e in by_file[f] if e.ended]
            flown = []
            for w in range(args.workers):
                path = os.path.join(run, f"episodes_{k}_{w}.csv")
                if os.path.exists(path):
                    flown += read_episodes_csv(path)
            t1 = time.monotonic()
            data = _all_episodes(run, by_file, model.config.obs_version)
            res = clone(model, data, CloneConfig(epochs=epochs[min(k, len(epochs) - 1)], steps=args.clone_steps,
                                                    lr=args.lr,
                                                    episodes_per_batch=args.batch,
                                                    decision_weight=args.decision_weight, loss=args.loss,
                                                    contact_weight=args.contact_weight,
                                                    contact_window=args.contact_window,
                                                    seed=args.seed + k),
                        os.path.join(run, "imitation.csv"), log_iteration=k)
            student = os.path.join(run, f"policy_{k}.uavw")
            write_weight_file(student, model, policy_version=k + 1,
                              training_step=init_steps + sum(len(e.obs) for e in data))
            row = {"iteration": k, "share": share, "episodes": len(flown),
                   "success": np.mean([r["outcome"] == "success" for r in flown]) if flown else float("nan"),
                   "success_static": _rate([e.goal for e in flown_eps if e.movers == 0]),
                   "success_movers": _rate([e.goal for e in flown_eps if e.movers > 0]),
                   "collisions_per_episode": np.mean([r["collisions"] for r in flown]) if flown else float("nan"),
                   "data_episodes": len(data), "data_steps": sum(len(e.obs) for e in data),
                   "train_loss": res["train_loss"], "holdout_loss": res["holdout_loss"],
                   "collect_s": t1 - t0, "clone_s": time.monotonic() - t1}
            new = not os.path.exists(log_path)
            with open(log_path, "a", newline="") as f:
                w = csv.DictWriter(f, fieldnames=LOG_COLUMNS)
                if new:
                    w.writeheader()
                w.writerow({c: (f"{v:.4f}" if isinstance(v, float) else v) for c, v in row.items()})
            plot(run)
            print(f"dagger {k}: share {share}, flown {len(flown)} episodes, success {row['success']:.1%} "
                  f"(static {row['success_static']:.1%}, with movers {row['success_movers']:.1%}), "
                  f"{row['collisions_per_episode']:.2f} collisions/ep; data {row['data_episodes']} episodes "
                  f"{row['data_steps']} steps; loss {res['train_loss']:.4f} / held-out {res['holdout_loss']:.4f}; "
                  f"{row['collect_s']:.0f} s + {row['clone_s']:.0f} s", file=sys.stderr, flush=True)
        shutil.copyfile(student, os.path.join(run, "policy_final.uavw"))
    except (DemoFileError, WeightFileError, EvaluationError, ValueError, OSError) as err:
        print(f"dagger: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Trainer benchmarks: PPO update throughput, where an update's time goes, LCM intake
throughput, and the summary of a real short training run (DESIGN 5, docs/training.md "Speed").

    python src/ppo_trainer/bench/bench_trainer.py [--variant dual] [--skip-intake]
    python src/ppo_trainer/bench/bench_trainer.py --real-run RUN_DIR   (after scripts/train.sh)

Prints human-readable lines and one `BENCH {json}` line per figure:
trainer.update.samples_per_s (the paper's update: 2048 steps, 4 epochs, 4 x 128 minibatches, on
the trainer's update_threads), the same on 1 and 2 compute threads and their ratio, the
alternative layouts (unpacked rows, context cached per update) for comparison;
trainer.update.cycle_s (what producers wait per update: batch, update, export + announce) and
each phase of it; trainer.lcm_intake.steps_per_s / loss_fraction (a publisher process floods
signed 32-step chunks at a fixed rate; the intake verifies and decodes them); with --real-run,
train.real_run.* from the run's updates.csv. Every comparison is round robin within one run:
the machine is shared, only ratios and medians of the same run mean something.
"""

from __future__ import annotations

import argparse
import copy
import json
import multiprocessing as mp
import os
import statistics
import time
from typing import Dict, List, Tuple

import torch

from ppo_trainer import lcm_codec as codec
from ppo_trainer.intake import LcmIntake
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.observation import OBS_DIM
from ppo_trainer.ppo import PPOConfig, PPOUpdater, build_batch, context_length
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.threads import compute_threads, set_compute_threads
from stream_producer import StreamProducer, ToyCorridorConfig


def bench(name: str, value: float, unit: str) -> None:
    print("BENCH " + json.dumps({"name": name, "value": float(f"{value:.4g}"), "unit": unit}), flush=True)


def realistic_chunks(variant: str, steps: int = 2048):
    """Two consecutive rollouts of 4 streams in a sim-sized corridor (fresh model, versions 0
    and 1): the second holds whole episodes and episodes that continue from the first (stored
    state + context)."""
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant=variant))
    env = ToyCorridorConfig(goal_distance_m=27.0, t_max=600)
    chunks: List = []
    prod = StreamProducer(copy.deepcopy(model), 0, 1, 1, chunks.append, n_envs=4, seed=0, env_config=env)
    prod.run(steps)
    prod.set_policy(copy.deepcopy(model), 1)
    prod.run(steps + 64)
    return model, chunks


def realistic_segments(variant: str, steps: int = 2048):
    model, chunks = realistic_chunks(variant, steps)
    sb = SegmentBuilder(OBS_DIM, context_length(model))
    for c in chunks:
        sb.add(c, c.policy_version == 1)
    return model, sb.take(1)


THREADS = (1, 2)
CYCLE_PHASES = ("batch_s", "check_s", "epochs_s", "export_s")  # what producers wait for
EPOCH_PARTS = ("context_s", "forward_s", "backward_s", "optimizer_s")


def bench_update(variant: str, repeats: int) -> Dict[Tuple[str, int], float]:
    """samples/s of PPOUpdater.update per (layout, compute threads), round robin."""
    model, segments = realistic_segments(variant)
    layouts = {"packed, context per minibatch": PPOConfig(),
               "unpacked, context per minibatch": PPOConfig(pack_sequences=False),
               "packed, context per update": PPOConfig(context_refresh="update"),
               # 2,048 steps per gradient step: the per-step cost at probe AI's minibatch size
               "packed, 16 x 128 minibatches": PPOConfig(seqs_per_minibatch=16)}
    batches = {label: build_batch(segments, model, None, cfg) for label, cfg in layouts.items()}
    runs = [(label, n) for label in layouts for n in THREADS]
    times: Dict[Tuple[str, int], List[float]] = {run: [] for run in runs}
    stats = {}
    for r in range(repeats):  # round robin, so that machine load hits every run alike
        for label, n in runs:
            up = PPOUpdater(copy.deepcopy(model), layouts[label], seed=r)
            with compute_threads(n):
                t = time.perf_counter()
                stats[label, n] = up.update(batches[label], version=1)
                times[label, n].append(time.perf_counter() - t)
    out = {}
    for label, n in runs:
        med = statistics.median(times[label, n])
        st = stats[label, n]
        out[label, n] = st.steps / med
        print(f"update {variant} [{label}, {n} thread{'s' if n > 1 else ''}]: {st.steps} steps in "
              f"{batches[label].n_sequences} rows, {st.minibatches} minibatches, median {med:.2f} s over "
              f"{repeats} -> {st.steps / med:.0f} samples/s (max |dlogp| {st.max_log_prob_diff:.1e})", flush=True)
    return out


def bench_clone(variant: str, repeats: int, steps_per_repeat: int = 8) -> Dict[int, float]:
    """Gradient steps/s of behaviour cloning (imitation.clone_loss, backward, Adam) on batches of
    4 episodes of 320 steps (DAgger's mean episode) per compute-thread count, round robin."""
    import numpy as np
    from ppo_trainer.demos import Episode
    from ppo_trainer.imitation import clone_loss
    rng = np.random.default_rng(0)
    eps = [Episode(source="bench", layout=0, movers=0, obs=rng.uniform(0, 1, (320, OBS_DIM)).astype(np.float32),
                   expert_u=rng.uniform(-1, 1, (320, 4)).astype(np.float32), expert_share=1.0, goal=False, ended=True)
           for _ in range(4)]
    torch.manual_seed(0)
    model = PolicyNet(PolicyConfig(variant=variant))
    opt = torch.optim.Adam(model.parameters(), lr=1e-5)
    times: Dict[int, List[float]] = {n: [] for n in THREADS}
    for _ in range(repeats):
        for n in THREADS:
            with compute_threads(n):
                t = time.perf_counter()
                for _ in range(steps_per_repeat):
                    loss = clone_loss(model, eps, 10.0)
                    opt.zero_grad()
                    loss.backward()
                    opt.step()
                times[n].append((time.perf_counter() - t) / steps_per_repeat)
    out = {n: 1.0 / statistics.median(times[n]) for n in THREADS}
    for n in THREADS:
        print(f"clone {variant} [{n} thread{'s' if n > 1 else ''}]: batches of 4 x 320 steps, median "
              f"{1e3 / out[n]:.0f} ms per gradient step over {repeats} x {steps_per_repeat} -> {out[n]:.2f} steps/s",
              flush=True)
    return out


def bench_cycle(variant: str, repeats: int) -> Dict[str, float]:
    """Medians of a real Trainer.update(): its phases as updates.csv has them (batch, log-prob
    check, epochs, export + announce, then the checkpoint while producers collect again) and
    the epochs' parts. cycle_s is the sum of the phases producers wait for."""
    import tempfile
    from ppo_trainer.trainer import Trainer, TrainerConfig
    _, chunks = realistic_chunks(variant)
    rows: List[Dict[str, float]] = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            tr = Trainer(TrainerConfig(variant=variant, out_dir=d, progress_bar=False, resume=False), use_lcm=False)
            tr.version = 1
            tr.feed([(c, c.policy_version == 1) for c in chunks])
            res = tr.update()
            tr.close()
        row = {k: float(res.row[k]) for k in CYCLE_PHASES + ("checkpoint_s",)}
        row.update({k: getattr(res.stats, k) for k in EPOCH_PARTS})
        row["cycle_s"] = sum(row[k] for k in CYCLE_PHASES)
        rows.append(row)
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    total = med["cycle_s"] + med["checkpoint_s"]
    print(f"update cycle {variant}: {res.stats.steps} steps on {tr.cfg.update_threads} compute threads, "
          f"medians of {repeats}:", flush=True)
    for k in CYCLE_PHASES + ("checkpoint_s",):
        print(f"  {k[:-2]:<12} {med[k]:6.3f} s {med[k] / total:6.1%}", flush=True)
        if k == "epochs_s":
            for part in EPOCH_PARTS:
                print(f"    {part[:-2]:<10} {med[part]:6.3f} s {med[part] / total:6.1%}", flush=True)
    print(f"  producers wait {med['cycle_s']:.3f} s (batch to announce); the checkpoint follows "
          f"while they collect", flush=True)
    return med


def bench_export(variant: str, repeats: int) -> None:
    """The weight file's reference outputs, same run: streaming replay (what parity files
    keep) vs one full-sequence pass (what the trainer's export uses)."""
    from ppo_trainer.model import replay_sequence, replay_stream
    from ppo_trainer.weights import reference_inputs
    model = PolicyNet(PolicyConfig(variant=variant)).eval()
    x = reference_inputs(model.config)
    forms = {"stream": replay_stream, "sequence": replay_sequence}
    times: Dict[str, List[float]] = {k: [] for k in forms}
    for _ in range(repeats):
        for label, fn in forms.items():
            t = time.perf_counter()
            fn(model, x)
            times[label].append(time.perf_counter() - t)
    s, q = statistics.median(times["stream"]), statistics.median(times["sequence"])
    print(f"export reference ({x.shape[0]} rows): streaming replay {s * 1e3:.1f} ms, full-sequence "
          f"pass {q * 1e3:.1f} ms ({s / q:.1f}x)", flush=True)
    bench("trainer.export.reference_stream_s", s, "s")
    bench("trainer.export.reference_sequence_s", q, "s")


def _number(text: str) -> object:
    """A numeric updates.csv value as float; text columns (lost_by_producer "1:0 2:0") as is."""
    try:
        return float(text)
    except ValueError:
        return text


def real_run(run_dir: str) -> None:
    """Summary of a finished scripts/train.sh run from its logs/updates.csv. Rates start at
    the end of the first update (workers starting and loading their first weights before it)."""
    import csv
    with open(os.path.join(run_dir, "logs", "updates.csv"), newline="") as f:
        rows = [{k: _number(v) for k, v in r.items() if v != ""} for r in csv.DictReader(f)]
    if len(rows) < 3:
        raise SystemExit(f"bench_trainer: {run_dir} has {len(rows)} updates, need at least 3")
    first, last, later = rows[0], rows[-1], rows[1:]
    rate = (last["training_step"] - first["training_step"]) / (last["wall_s"] - first["wall_s"])
    period = statistics.median(b["wall_s"] - a["wall_s"] for a, b in zip(rows, rows[1:]))
    wait = statistics.median(sum(r[k] for k in CYCLE_PHASES) for r in later)
    dlogp = max(r["max_log_prob_diff"] for r in rows)
    print(f"real run {run_dir}: {len(rows)} updates, {int(last['training_step'])} steps; after the first "
          f"{rate:.0f} steps/s, median {period:.2f} s per update = {wait:.2f} s producers wait (batch to "
          f"announce) + {period - wait:.2f} s rollout, hand-over and checkpoint; max |dlogp| {dlogp:.1e}",
          flush=True)
    print("  phases (median): " + ", ".join(f"{k[:-2]} {statistics.median(r[k] for r in later):.3f} s"
                                          for k in CYCLE_PHASES + ("checkpoint_s",)), flush=True)
    bench("train.real_run.steps_per_s", rate, "steps/s")
    bench("train.real_run.update_period_s", period, "s")
    bench("train.real_run.wait_s", wait, "s")
    bench("train.real_run.max_log_prob_diff", dlogp, "nats")


def _flood(url: str, channel: str, key: bytes, session: int, n_chunks: int, rate_hz: float) -> None:
    import lcm
    import numpy as np
    lc = lcm.LCM(url)
    rng = np.random.default_rng(0)
    base = codec.Chunk(producer_id=1, run_id=1, episode_id=0, sequence=0, first_step=0, memory_start=0,
                       policy_version=0, obs=rng.uniform(0, 1, (32, OBS_DIM)).astype(np.float32),
                       u=np.zeros((32, 4), np.float32), log_prob=np.zeros(32, np.float32),
                       value=np.zeros(32, np.float32), reward=np.zeros(32, np.float32),
                       reward_terms=np.zeros((32, 5), np.float32), collided=np.zeros(32, bool),
                       terminated=np.zeros(32, bool), truncated=np.zeros(32, bool),
                       lstm_h=np.zeros(128, np.float32), lstm_c=np.zeros(128, np.float32))
    messages = []
    for i in range(n_chunks):
        base.sequence, base.first_step = i, 32 * i
        messages.append(codec.seal(key, channel, session, codec.encode_chunk(base)))
    t0 = time.perf_counter()
    for i, m in enumerate(messages):
        while time.perf_counter() < t0 + i / rate_hz:
            pass
        lc.publish(channel, m)


def bench_intake(steps_per_s: float, seconds: float) -> None:
    url = codec.DEFAULT_URL
    channel = codec.rollout_channel(f"BENCH{os.getpid()}_")
    key, session = os.urandom(32), 7
    rate = steps_per_s / 32
    n = int(rate * seconds)
    with LcmIntake(url, key, channel, session) as intake:
        ctx = mp.get_context("spawn")
        pub = ctx.Process(target=_flood, args=(url, channel, key, session, n, rate))
        pub.start()
        first = None
        got = 0
        deadline = time.monotonic() + seconds * 3 + 10
        while time.monotonic() < deadline:
            got += sum(c.n for c, _ in intake.drain(0))
            if got and first is None:
                first = time.perf_counter()
            if not pub.is_alive() and intake.queued() == 0:
                time.sleep(0.2)
                if intake.queued() == 0:
                    break
            time.sleep(0.01)
        elapsed = time.perf_counter() - (first or time.perf_counter())
        pub.join()
        k = intake.counters()
    if pub.exitcode != 0:
        raise RuntimeError(f"intake benchmark: the publisher process failed (exit code {pub.exitcode})")
    sent = n * 32
    loss = 1.0 - got / sent
    print(f"intake: offered {steps_per_s:.0f} steps/s for {seconds:.0f} s: received {got}/{sent} steps "
          f"({k.total('lost')} chunks lost in sequence, {k.unattributed.decode_failures} decode failures) "
          f"in {elapsed:.2f} s -> {got / max(elapsed, 1e-9):.0f} steps/s", flush=True)
    bench("trainer.lcm_intake.steps_per_s", got / max(elapsed, 1e-9), "steps/s")
    bench("trainer.lcm_intake.loss_fraction", loss, "fraction")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--variant", default="dual")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--intake-rate", type=float, default=25000.0, help="offered steps/s")
    p.add_argument("--intake-seconds", type=float, default=4.0)
    p.add_argument("--skip-intake", action="store_true")
    p.add_argument("--intake-only", action="store_true")
    p.add_argument("--real-run", metavar="RUN_DIR", help="summarise a finished scripts/train.sh run")
    args = p.parse_args()
    set_compute_threads(1)
    if args.real_run:
        real_run(args.real_run)
        return 0
    if args.intake_only:
        bench_intake(args.intake_rate, args.intake_seconds)
        return 0
    from ppo_trainer.trainer import TrainerConfig
    threads = TrainerConfig().update_threads
    rates = bench_update(args.variant, args.repeats)
    paper = "packed, context per minibatch"
    bench("trainer.update.samples_per_s", rates[paper, threads], "steps/s")
    for n in THREADS:
        bench(f"trainer.update.samples_per_s_{n}_thread{'s' if n > 1 else ''}", rates[paper, n], "steps/s")
    bench("trainer.update.speedup_2_threads", rates[paper, 2] / rates[paper, 1], "ratio")
    bench("trainer.update.unpacked_samples_per_s", rates["unpacked, context per minibatch", threads], "steps/s")
    bench("trainer.update.context_per_update_samples_per_s", rates["packed, context per update", threads], "steps/s")
    big = rates["packed, 16 x 128 minibatches", threads]
    bench("trainer.update.minibatch_2048_samples_per_s", big, "steps/s")
    bench("trainer.update.minibatch_2048_speedup", big / rates[paper, threads], "ratio")
    clone_rates = bench_clone(args.variant, args.repeats)
    for n in THREADS:
        bench(f"imitation.clone.steps_per_s_{n}_thread{'s' if n > 1 else ''}", clone_rates[n], "steps/s")
    bench("imitation.clone.speedup_2_threads", clone_rates[2] / clone_rates[1], "ratio")
    cycle = bench_cycle(args.variant, args.repeats)
    bench("trainer.update.cycle_s", cycle["cycle_s"], "s")
    for k in CYCLE_PHASES + ("checkpoint_s",) + EPOCH_PARTS:
        bench(f"trainer.update.phase.{k}", cycle[k], "s")
    bench_export(args.variant, args.repeats)
    if not args.skip_intake:
        bench_intake(args.intake_rate, args.intake_seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

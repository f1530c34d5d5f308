"""Trainer benchmarks: PPO update throughput and LCM intake throughput (DESIGN 5).

    python -m ppo_trainer.bench_trainer [--variant dual] [--skip-intake]

Prints human-readable lines and one `BENCH {json}` line per figure:
trainer.update.samples_per_s (the paper's update: 2048 steps, 4 epochs, 4 x 128 minibatches,
on one thread), the same with the alternative layouts (unpacked rows, context cached per
update) for comparison, trainer.update.cycle_s (what producers wait per update: batch, update,
export, checkpoint), and trainer.lcm_intake.steps_per_s / loss_fraction (a publisher
process floods signed 32-step chunks at a fixed rate; the intake verifies and decodes them).
"""

from __future__ import annotations

import argparse
import copy
import json
import multiprocessing as mp
import os
import statistics
import time
from typing import Dict, List

import torch

from ppo_trainer import lcm_codec as codec
from ppo_trainer.intake import LcmIntake
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.observation import OBS_DIM
from ppo_trainer.ppo import PPOConfig, PPOUpdater, build_batch, context_length
from ppo_trainer.segments import SegmentBuilder
from ppo_trainer.stream_producer import StreamProducer, ToyCorridorConfig


def bench(name: str, value: float, unit: str) -> None:
    print("BENCH " + json.dumps({"name": name, "value": round(value, 3), "unit": unit}), flush=True)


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


def bench_cycle(variant: str, repeats: int) -> float:
    """Seconds the trainer keeps producers waiting per update: segments -> batch -> PPO
    update -> weight file export + announce (producers resume here) -> checkpoint -> log."""
    import tempfile
    from ppo_trainer.trainer import Trainer, TrainerConfig
    _, chunks = realistic_chunks(variant)
    times = []
    for r in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            tr = Trainer(TrainerConfig(variant=variant, out_dir=d, progress_bar=False, resume=False), use_lcm=False)
            tr.version = 1
            tr.feed([(c, c.policy_version == 1) for c in chunks])
            t = time.perf_counter()
            res = tr.update()
            times.append(time.perf_counter() - t)
            tr.close()
    med = statistics.median(times)
    print(f"update cycle {variant}: {res.stats.steps} steps, median {med:.2f} s over {repeats} "
          f"(batch + update + export + checkpoint + log)", flush=True)
    return med


def bench_update(variant: str, repeats: int) -> Dict[str, float]:
    model, segments = realistic_segments(variant)
    layouts = {"packed, context per minibatch": PPOConfig(),
               "unpacked, context per minibatch": PPOConfig(pack_sequences=False),
               "packed, context per update": PPOConfig(context_refresh="update")}
    batches = {label: build_batch(segments, model, None, cfg) for label, cfg in layouts.items()}
    times: Dict[str, List[float]] = {label: [] for label in layouts}
    stats = {}
    for r in range(repeats):  # round robin, so that machine load hits every layout alike
        for label, cfg in layouts.items():
            up = PPOUpdater(copy.deepcopy(model), cfg, seed=r)
            t = time.perf_counter()
            stats[label] = up.update(batches[label], version=1)
            times[label].append(time.perf_counter() - t)
    out = {}
    for label in layouts:
        med = statistics.median(times[label])
        st = stats[label]
        out[label] = st.steps / med
        print(f"update {variant} [{label}]: {st.steps} steps in {batches[label].n_sequences} rows, "
              f"{st.minibatches} minibatches, median {med:.2f} s over {repeats} -> {st.steps / med:.0f} "
              f"samples/s (max |dlogp| {st.max_log_prob_diff:.1e})", flush=True)
    return out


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
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--intake-rate", type=float, default=25000.0, help="offered steps/s")
    p.add_argument("--intake-seconds", type=float, default=4.0)
    p.add_argument("--skip-intake", action="store_true")
    p.add_argument("--intake-only", action="store_true")
    args = p.parse_args()
    torch.set_num_threads(1)
    if args.intake_only:
        bench_intake(args.intake_rate, args.intake_seconds)
        return 0
    rates = bench_update(args.variant, args.repeats)
    bench("trainer.update.samples_per_s", rates["packed, context per minibatch"], "steps/s")
    bench("trainer.update.unpacked_samples_per_s", rates["unpacked, context per minibatch"], "steps/s")
    bench("trainer.update.context_per_update_samples_per_s", rates["packed, context per update"], "steps/s")
    bench("trainer.update.cycle_s", bench_cycle(args.variant, args.repeats), "s")
    if not args.skip_intake:
        bench_intake(args.intake_rate, args.intake_seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Torch baseline for the C++ policy step (DESIGN 5): one stream, one thread, eager, no_grad.

    python src/ppo_trainer/bench/bench_policy_torch.py [--steps 3000] [--warmup 300]

Each variant (dual with the gate) runs `PolicyNet.step`, the streaming algorithm the C++ core
mirrors, on one long stream: episodes run to t_max (600) so the attention window is full for
most steps, as in flight. Prints a table and BENCH lines `policy.<variant>.torch_step_median`,
`.torch_step_p99` (us) and `.params` (count).
"""

from __future__ import annotations

import os

# Debian's torch calls OpenBLAS (pthreads) for matrix-vector products; torch.set_num_threads
# does not reach its pool, and on 2 cores its threads cost more than they give (median dual
# step 850 -> 735 us measured). Must be set before the library loads.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from typing import List, Optional  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from ppo_trainer.export import build_model  # noqa: E402
from ppo_trainer.model import param_count  # noqa: E402
from ppo_trainer.weights import reference_inputs  # noqa: E402

VARIANTS = (("mlp", None), ("lstm", None), ("transformer", None), ("dual", "gate"))


def bench_variant(variant: str, fusion: Optional[str], steps: int, warmup: int) -> np.ndarray:
    """Per-step wall times in microseconds."""
    model = build_model(variant, fusion, "random", seed=0, window=64)
    obs = torch.from_numpy(reference_inputs(model.config, seed=0)[:, 1:].copy())
    rows = obs.shape[0]
    times = np.empty(steps, dtype=np.float64)
    st = model.initial_state()
    step = model.step
    clock = time.perf_counter_ns
    with torch.no_grad():
        for t in range(warmup):
            step(obs[t % rows], t == 0, st)
        for t in range(steps):
            x = obs[t % rows]
            t0 = clock()
            step(x, False, st)
            times[t] = (clock() - t0) * 1e-3
    return times


def bench_line(name: str, value: float, unit: str) -> str:
    number = value if isinstance(value, int) else round(float(value), 3)
    return "BENCH " + json.dumps({"name": name, "value": number, "unit": unit})


def main(argv: Optional[List[str]] = None) -> int:
    torch.set_num_threads(1)
    p = argparse.ArgumentParser(description="Torch streaming policy step, per variant.")
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--warmup", type=int, default=300)
    args = p.parse_args(argv)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread (OPENBLAS_NUM_THREADS="
          f"{os.environ['OPENBLAS_NUM_THREADS']}), eager, no_grad, streaming step, W=64")
    print(f"{'variant':<12} {'params':>9} {'median us':>10} {'p99 us':>9} {'steps/s':>9}")
    lines = []
    for variant, fusion in VARIANTS:
        times = bench_variant(variant, fusion, args.steps, args.warmup)
        n = param_count(build_model(variant, fusion, "fresh", seed=0, window=64))
        median, p99 = float(np.median(times)), float(np.percentile(times, 99))
        print(f"{variant:<12} {n:>9,d} {median:>10.1f} {p99:>9.1f} {1e6 / median:>9.0f}")
        lines += [bench_line(f"policy.{variant}.torch_step_median", median, "us"),
                  bench_line(f"policy.{variant}.torch_step_p99", p99, "us"),
                  bench_line(f"policy.{variant}.params", n, "count")]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

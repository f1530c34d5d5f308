"""Writes a weight file (docs/weight_format.md) from a fresh or a trained model.

    python -m ppo_trainer.export --variant dual --fusion gate --init random --seed 0 --out FILE
    python -m ppo_trainer.export --checkpoint CKPT --out FILE

`--init random` is for parity tests: the CleanRL init, then every parameter that init leaves at
0 or 1 (biases, layer norms, log-std, normalisation stats) drawn at random, so that a loader that
drops or swaps any tensor fails its reference replay. `--init fresh` is the model a trainer
starts from. `--checkpoint` takes a trainer checkpoint (checkpoint.py).
"""

from __future__ import annotations

import argparse
import sys
from typing import List, Optional

import torch
from torch import nn

from ppo_trainer import checkpoint
from ppo_trainer.model import FUSIONS, VARIANTS, PolicyConfig, PolicyNet
from ppo_trainer.weights import write_weight_file


@torch.no_grad()
def randomise_for_parity(model: PolicyNet, seed: int) -> None:
    """Gives every tensor the CleanRL init leaves constant a distinct random value."""
    gen = torch.Generator().manual_seed(seed + 1)

    def uniform(t: torch.Tensor, lo: float, hi: float) -> None:
        t.copy_(lo + (hi - lo) * torch.rand(t.shape, generator=gen))

    c = model.config
    uniform(model.obs_mean, 0.0, 0.2)
    uniform(model.obs_std, 0.7, 1.1)
    for m in model.modules():
        if isinstance(m, nn.Linear) and m.bias is not None:
            uniform(m.bias, -0.1, 0.1)
        elif isinstance(m, nn.LayerNorm):
            uniform(m.weight, 0.8, 1.2)
            uniform(m.bias, -0.1, 0.1)
        elif isinstance(m, nn.LSTM):
            uniform(m.bias_ih_l0, -0.2, 0.2)
            uniform(m.bias_hh_l0, -0.2, 0.2)
        elif isinstance(m, nn.MultiheadAttention):
            uniform(m.in_proj_bias, -0.1, 0.1)
    # One dimension under log_std_min and one over log_std_max so that the clamp is exercised.
    pattern = [-0.5, -0.3, c.log_std_min - 1.0, c.log_std_max + 0.5]
    model.actor_logstd.copy_(torch.tensor([pattern[i % 4] for i in range(c.act_dim)]))


def build_model(variant: str, fusion: Optional[str], init: str, seed: int, window: int) -> PolicyNet:
    torch.manual_seed(seed)
    model = PolicyNet(PolicyConfig(variant=variant, fusion=fusion, window=window))
    if init == "random":
        randomise_for_parity(model, seed)
    return model.eval()


def main(argv: Optional[List[str]] = None) -> int:
    torch.set_num_threads(1)
    p = argparse.ArgumentParser(description="Write a policy weight file (docs/weight_format.md).")
    p.add_argument("--out", required=True, help="weight file to write (replaced atomically)")
    p.add_argument("--variant", choices=VARIANTS, default="dual")
    p.add_argument("--fusion", choices=FUSIONS, default=None, help="dual only; default gate")
    p.add_argument("--init", choices=("random", "fresh"), default="random")
    p.add_argument("--seed", type=int, default=0, help="init and reference-sequence seed")
    p.add_argument("--window", type=int, default=PolicyConfig.window, help="attention window W")
    p.add_argument("--checkpoint", help="torch checkpoint {config, model, ...} of a trained model")
    p.add_argument("--policy-version", type=int, default=None)
    p.add_argument("--training-step", type=int, default=None)
    args = p.parse_args(argv)
    try:
        if args.checkpoint:
            model, blob = checkpoint.load_model(args.checkpoint)
            model.eval()
            version = int(blob.get("policy_version", 0))
            trained = int(blob.get("training_step", 0))
        else:
            model = build_model(args.variant, args.fusion, args.init, args.seed, args.window)
            version, trained = 0, 0
        if args.policy_version is not None:
            version = args.policy_version
        if args.training_step is not None:
            trained = args.training_step
        sha = write_weight_file(args.out, model, policy_version=version, training_step=trained,
                                reference_seed=args.seed)
    except (ValueError, OSError, RuntimeError) as err:
        print(f"export: {err}", file=sys.stderr)
        return 2
    c = model.config
    label = c.variant if c.fusion is None else f"{c.variant}/{c.fusion}"
    print(f"wrote {args.out}: {label}, W={c.window}, version {version}, sha256 {sha}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

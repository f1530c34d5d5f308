"""Writes log N(u; mean, exp(log_std)) cases computed by torch.distributions.Normal, one per
line: mean[4] log_std[4] u[4] log_prob, for test_sampler.cpp (real torch numbers)."""

import sys

import torch

torch.set_num_threads(1)


def main(path: str) -> None:
    gen = torch.Generator().manual_seed(1234)
    rows = []
    for k in range(64):
        mean = torch.rand(4, generator=gen) * 2.0 - 1.0
        log_std = torch.rand(4, generator=gen) * 6.0 - 5.0  # the clamp range [-5, 1]
        scale = 3.0 if k % 4 == 0 else 1.0  # some u far out in the tails
        u = mean + torch.exp(log_std) * scale * torch.randn(4, generator=gen)
        lp = torch.distributions.Normal(mean, torch.exp(log_std)).log_prob(u).sum(-1)
        rows.append(" ".join(f"{v:.9g}" for v in [*mean.tolist(), *log_std.tolist(), *u.tolist(), lp.item()]))
    with open(path, "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])

#!/usr/bin/env python3
"""Exports a randomly initialised policy for the policy_node rostests and prints only its path,
so that a launch file can take it as a parameter before any node starts:

    <param name="/uav0/policy/weights" type="str"
           command="rosrun dual_memory_policy export_test_weights.py --seed 0"/>

The path is named by its content (variant, fusion, seed, version), so parallel tests that ask for
the same model share one file; the exporter replaces it atomically.
"""
import argparse
import contextlib
import os
import sys
import tempfile
from typing import List, Optional


def weights_path(variant: str, fusion: str, seed: int, version: int) -> str:
    directory = os.path.join(tempfile.gettempdir(), f"uavnav_test_weights_{os.getuid()}")
    os.makedirs(directory, exist_ok=True)
    model = f"{variant}_{fusion}" if variant == "dual" else variant
    return os.path.join(directory, f"{model}_seed{seed}_v{version}.uavw")


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--variant", default="dual")
    p.add_argument("--fusion", default="gate")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--policy-version", type=int, default=0)
    args = p.parse_args(argv)

    from ppo_trainer import export  # torch: imported only when needed

    out = weights_path(args.variant, args.fusion, args.seed, args.policy_version)
    export_args = ["--variant", args.variant, "--init", "random", "--seed", str(args.seed),
                   "--policy-version", str(args.policy_version), "--out", out]
    if args.variant == "dual":
        export_args[2:2] = ["--fusion", args.fusion]
    # stdout carries the path alone; the exporter's report goes to stderr.
    with contextlib.redirect_stdout(sys.stderr):
        rc = export.main(export_args)
    if rc != 0:
        return rc
    sys.stdout.write(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

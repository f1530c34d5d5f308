"""The toy stream producer and the trainer benchmarks live in ../bench (run by scripts/bench.sh,
not shipped in the ppo_trainer package); the tests import them from there."""

import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench"
sys.path.insert(0, str(BENCH))

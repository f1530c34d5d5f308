"""policy_replay (C++) against ppo_trainer.replay (torch) on a long stream: several episodes,
one longer than t_max (both reset their memory there), and its refusals of bad input."""

import os
import subprocess
from pathlib import Path
from typing import List, Optional

import numpy as np
import pytest
import torch

from ppo_trainer import export, replay

torch.set_num_threads(1)

REPO = Path(__file__).resolve().parents[3]


def find_policy_replay() -> Optional[Path]:
    """$DMP_POLICY_REPLAY, then every catkin prefix on CMAKE_PREFIX_PATH, then the repo's devel."""
    candidates: List[Path] = []
    if os.environ.get("DMP_POLICY_REPLAY"):
        candidates.append(Path(os.environ["DMP_POLICY_REPLAY"]))
    for prefix in filter(None, os.environ.get("CMAKE_PREFIX_PATH", "").split(":")):
        candidates.append(Path(prefix) / "lib" / "dual_memory_policy" / "policy_replay")
    candidates.append(REPO / "catkin_ws" / "devel" / "lib" / "dual_memory_policy" / "policy_replay")
    return next((c for c in candidates if c.is_file() and os.access(c, os.X_OK)), None)


@pytest.fixture(scope="module")
def binary() -> Path:
    path = find_policy_replay()
    if path is None:
        pytest.fail("policy_replay not built: run `make build` (or set DMP_POLICY_REPLAY)")
    return path


def long_stream(rows: int, starts: List[int], seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.zeros((rows, 372), dtype=np.float32)
    x[:, 1:361] = rng.uniform(0.0, 1.0, (rows, 360))
    x[:, 361:] = rng.normal(0.0, 0.5, (rows, 11))
    x[starts, 0] = 1.0
    return x


@pytest.fixture(scope="module", params=[("dual", "gate"), ("dual", "concat"), ("lstm", None), ("transformer", None)],
                ids=["dual-gate", "dual-concat", "lstm", "transformer"])
def weights(request, tmp_path_factory) -> Path:
    variant, fusion = request.param
    path = tmp_path_factory.mktemp("w") / f"{variant}.uavw"
    args = ["--variant", variant, "--init", "random", "--seed", "11", "--out", str(path)]
    if fusion:
        args += ["--fusion", fusion]
    assert export.main(args) == 0
    return path


def run(binary: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(binary), *args], capture_output=True, text=True, timeout=120)


def test_policy_replay_matches_torch_replay_over_1400_steps(binary, weights, tmp_path):
    # Episode 0 runs 700 steps: past t_max = 600, where both sides start a fresh memory.
    x = long_stream(1400, [0, 700, 1000], seed=3)
    np.save(tmp_path / "in.npy", x)
    done = run(binary, str(weights), str(tmp_path / "in.npy"), str(tmp_path / "cpp.npy"))
    assert done.returncode == 0, done.stderr
    assert replay.main([str(weights), str(tmp_path / "in.npy"), str(tmp_path / "torch.npy")]) == 0
    cpp, ref = np.load(tmp_path / "cpp.npy"), np.load(tmp_path / "torch.npy")
    assert cpp.dtype == np.float32 and cpp.shape == ref.shape == (1400, 10)
    assert np.array_equal(np.isnan(cpp), np.isnan(ref))
    assert np.nanmax(np.abs(cpp - ref)) <= 1e-4
    # The outputs move with the memory: not a constant the comparison could pass trivially.
    assert np.std(cpp[:, 8]) > 1e-3


def test_policy_replay_resets_at_t_max_like_a_new_episode(binary, weights, tmp_path):
    x = long_stream(650, [0], seed=4)
    flagged = x.copy()
    flagged[600, 0] = 1.0
    np.save(tmp_path / "a.npy", x)
    np.save(tmp_path / "b.npy", flagged)
    assert run(binary, str(weights), str(tmp_path / "a.npy"), str(tmp_path / "a_out.npy")).returncode == 0
    assert run(binary, str(weights), str(tmp_path / "b.npy"), str(tmp_path / "b_out.npy")).returncode == 0
    a, b = np.load(tmp_path / "a_out.npy"), np.load(tmp_path / "b_out.npy")
    assert np.array_equal(a, b, equal_nan=True)


@pytest.mark.parametrize("make,fragment", [
    (lambda x: x.astype(np.float64), "float32"),
    (lambda x: x[:, :371], "must have shape (T >= 1, 372)"),
    (lambda x: np.where(np.arange(x.shape[0])[:, None] == 5, 0.5, x).astype(np.float32), "column 0 (episode start)"),
    (lambda x: np.where(np.arange(372)[None, :] == 42, np.nan, x).astype(np.float32), "is not finite"),
])
def test_policy_replay_refuses_bad_input_naming_the_fault(binary, weights, tmp_path, make, fragment):
    np.save(tmp_path / "bad.npy", make(long_stream(20, [0], seed=5)))
    done = run(binary, str(weights), str(tmp_path / "bad.npy"), str(tmp_path / "out.npy"))
    assert done.returncode != 0
    assert fragment in done.stderr
    assert not (tmp_path / "out.npy").exists()


def test_policy_replay_refuses_corrupt_weights(binary, weights, tmp_path):
    data = bytearray(weights.read_bytes())
    data[len(data) // 2] ^= 0x10
    bad = tmp_path / "bad.uavw"
    bad.write_bytes(bytes(data))
    np.save(tmp_path / "in.npy", long_stream(20, [0], seed=6))
    done = run(binary, str(bad), str(tmp_path / "in.npy"), str(tmp_path / "out.npy"))
    assert done.returncode != 0
    assert "weight file refused: sha256 mismatch" in done.stderr


def test_policy_replay_usage_error_without_arguments(binary):
    done = run(binary)
    assert done.returncode == 2
    assert "usage:" in done.stderr

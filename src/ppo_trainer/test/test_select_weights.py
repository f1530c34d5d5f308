"""select_weights: the best file by a validation flight is chosen whatever its age, and a run
directory without weight files is one message and a non-zero exit."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from ppo_trainer import select_weights as sw

REPO = Path(__file__).resolve().parents[3]
SHIPPED = REPO / "src" / "dual_memory_policy" / "weights" / "dual_gate.uavw"


def test_the_file_that_flies_best_is_selected_even_when_a_newer_one_exists(tmp_path):
    weights = tmp_path / "weights"
    weights.mkdir()
    shutil.copyfile(SHIPPED, weights / "policy_000100.uavw")
    subprocess.run([sys.executable, "-m", "ppo_trainer.export", "--variant", "mlp", "--init", "random",
                    "--seed", "2", "--out", str(weights / "policy_000200.uavw")], check=True, capture_output=True)
    best = sw.select(sw.parse_args(["--run", str(tmp_path), "--episodes", "12", "--seed", "7", "--envs", "4"]))
    assert best.version == 100 and best.success_pct > 0.0
    assert (weights / sw.SELECTED).read_bytes() == SHIPPED.read_bytes()


def test_a_directory_without_weight_files_is_refused(tmp_path, capsys):
    (tmp_path / "weights").mkdir()
    assert sw.main(["--run", str(tmp_path)]) == 1
    assert "no policy_NNNNNN.uavw" in capsys.readouterr().err
    assert sw.main(["--run", str(tmp_path / "missing")]) == 1
    assert "does not exist" in capsys.readouterr().err

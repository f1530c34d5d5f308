"""scripts/chaos_train.sh in a short form (issue 8, 7): a real `make train` run (scripts/train.sh:
trainer, one rollout_worker, real LCM on a port of its own) whose trainer is SIGKILLed at 5 random
moments and resumed each time; the script's verdict (ppo_trainer.run_check and the C++ loader)
must be PASS, and the run's log must show every resume."""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

from worker_process import find_worker

ROOT = Path(__file__).resolve().parents[3]
URL = "udpm://239.255.76.67:7854?ttl=0&recv_buf_size=8388608"


def test_five_sigkills_of_the_trainer_leave_a_whole_log_and_verified_weights(tmp_path: Path) -> None:
    config = tmp_path / "trainer.yaml"
    config.write_text("variant: mlp\nsteps_per_update: 256\nprogress_bar: false\n")
    run_dir = tmp_path / "run"
    # Every kill must land before the run ends: on an idle core this worker trains ~2,400 steps/s,
    # so five windows of 3 s (each start's first ~1 s is start-up) stay well short of 40,000.
    env = dict(os.environ, KILLS="5", STEPS="40000", WORKERS="1", ENVS="4", KILL_WINDOW_S="3",
               CHAOS_SEED=str(os.getpid()), RUN_DIR=str(run_dir), TRAINER_CONFIG=str(config),
               PREFIX=f"RWCHAOS{os.getpid()}_", UAVNAV_LCM_URL=URL, ROLLOUT_WORKER=str(find_worker()))
    res = subprocess.run(["bash", str(ROOT / "scripts" / "chaos_train.sh")], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=600)
    out = res.stdout + res.stderr
    assert res.returncode == 0 and "chaos_train: PASS" in out, out[-4000:]
    assert out.count("chaos_train: kill ") == 5, out
    assert "run_check: PASS" in out, out
    log = (run_dir / "trainer.log").read_text(errors="replace")
    assert log.count("[ppo_trainer] variant") == 6, log[-3000:]
    with open(run_dir / "logs" / "updates.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert int(rows[-1]["training_step"]) >= 40000

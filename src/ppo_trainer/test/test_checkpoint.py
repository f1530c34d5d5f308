"""Checkpoint -> SIGKILL mid-run -> resume gives the same weights as an uninterrupted run."""

import csv
import os
import signal
import subprocess
import sys
import time

import torch

from conftest import BENCH
from ppo_trainer import checkpoint as ckpt

DRIVER = os.path.join(os.path.dirname(__file__), "offline_train_driver.py")
N_UPDATES = 4


def run_driver(out_dir, kill_after_line=None, timeout_s=300):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(BENCH), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.Popen([sys.executable, DRIVER, str(out_dir), str(N_UPDATES)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    deadline = time.monotonic() + timeout_s
    for line in proc.stdout:
        lines.append(line.strip())
        if kill_after_line is not None and line.startswith(kill_after_line):
            time.sleep(0.3)  # inside the update (or its checkpoint write)
            proc.send_signal(signal.SIGKILL)
            break
        assert time.monotonic() < deadline, lines
    rc = proc.wait(timeout=timeout_s)
    return rc, lines


def test_killed_trainer_resumes_to_the_same_weights_as_an_uninterrupted_run(tmp_path):
    rc, lines = run_driver(tmp_path / "straight")
    assert rc == 0, lines
    assert all(float(l.split()[-1]) < 1e-4 for l in lines if l.startswith("done")), lines

    killed = tmp_path / "killed"
    rc, lines = run_driver(killed, kill_after_line="feeding 3")
    assert rc == -signal.SIGKILL, lines
    state = ckpt.load(str(killed / "checkpoint.pt"), restore_rng=False)  # never torn
    assert state["update"] in (2, 3)
    assert not [f for f in os.listdir(killed) if f.startswith(".tmp_")]
    rc, lines = run_driver(killed)
    assert rc == 0, lines
    assert lines[0] == f"start {state['update']}"

    a = torch.load(tmp_path / "straight" / "final.pt")
    b = torch.load(killed / "final.pt")
    assert a.keys() == b.keys()
    for k in a:
        assert torch.equal(a[k], b[k]), k
    with open(killed / "logs" / "updates.csv") as f:
        updates = [int(r["update"]) for r in csv.DictReader(f)]
    assert updates == list(range(1, N_UPDATES + 1))

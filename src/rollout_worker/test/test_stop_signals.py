"""SIGINT and SIGTERM stop a fast-path training run cleanly, however it was started: the
trainer (python -m ppo_trainer.trainer) finishes the update in progress, writes its checkpoint
and logs and exits 0; a rollout_worker ends its episodes, sends them and exits 0; and
scripts/train.sh passes the signal on to all of them. The trainer gets its LCM URL from
--lcm-url (a port that is not the default: the run only trains if the flag reaches it)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import List

import pytest
import torch

from worker_process import find_worker, new_key_file

ROOT = Path(__file__).resolve().parents[3]
URL = "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=8388608"
SIGNALS = [signal.SIGINT, signal.SIGTERM]


def trainer_yaml(tmp_path: Path) -> Path:
    path = tmp_path / "trainer.yaml"
    path.write_text("variant: mlp\nsteps_per_update: 256\nprogress_bar: false\n")
    return path


def update_rows(run_dir: Path) -> List[dict]:
    path = run_dir / "logs" / "updates.csv"
    if not path.exists():
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def wait_for_updates(run_dir: Path, procs: List[subprocess.Popen], n: int = 1, timeout_s: float = 180.0) -> None:
    deadline = time.monotonic() + timeout_s
    while len(update_rows(run_dir)) < n:
        assert time.monotonic() < deadline, f"no update in {timeout_s} s"
        assert all(p.poll() is None for p in procs), [p.returncode for p in procs]
        time.sleep(0.5)


def assert_checkpoint_matches_the_log(run_dir: Path) -> None:
    state = torch.load(run_dir / "checkpoint.pt", map_location="cpu")
    rows = update_rows(run_dir)
    assert int(state["update"]) == len(rows) >= 1
    assert int(rows[-1]["update"]) == len(rows)


def processes_with(text: str) -> List[int]:
    """Ids of the processes whose command line contains text (our unique prefix)."""
    out = []
    for pid in os.listdir("/proc"):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if text.encode() in f.read():
                    out.append(int(pid))
        except (OSError, ValueError):
            pass
    return out


@pytest.mark.parametrize("sig", SIGNALS, ids=lambda s: s.name)
def test_trainer_and_worker_started_by_hand_stop_cleanly(tmp_path: Path, sig: signal.Signals) -> None:
    worker = find_worker()
    key_file = new_key_file(tmp_path)
    prefix = f"RWSTOP{os.getpid()}_{sig.name}_"
    run_dir = tmp_path / "run"
    trainer = subprocess.Popen([sys.executable, "-m", "ppo_trainer.trainer", "--config", str(trainer_yaml(tmp_path)),
                                "--out", str(run_dir), "--steps", str(10**9), "--lcm-url", URL, "--prefix", prefix,
                                "--key-file", str(key_file)],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rw = subprocess.Popen([str(worker), f"--key_file={key_file}", f"--channel_prefix={prefix}", "--num_envs=4",
                           f"--lcm_url={URL}", "--status_period_s=0"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_updates(run_dir, [trainer, rw])
        trainer.send_signal(sig)
        out, _ = trainer.communicate(timeout=120)
        assert trainer.returncode == 0, out[-3000:]
        assert f"{sig.name}: stopped at update" in out, out[-3000:]
        assert_checkpoint_matches_the_log(run_dir)
        rw.send_signal(sig)
        _, err = rw.communicate(timeout=60)
        assert rw.returncode == 0, err[-3000:]
        assert " done: " in err, err[-3000:]
    finally:
        for p in (trainer, rw):
            if p.poll() is None:
                p.kill()
                p.wait()


# (signal, SIGINT ignored when train.sh starts): a script's background job starts that way.
TRAIN_SH_CASES = [(signal.SIGINT, False), (signal.SIGTERM, False), (signal.SIGINT, True)]


@pytest.mark.parametrize("sig, sigint_ignored", TRAIN_SH_CASES,
                         ids=lambda c: c.name if isinstance(c, signal.Signals) else ("ignored" if c else "default"))
def test_train_sh_passes_the_signal_on_and_everything_stops_cleanly(tmp_path: Path, sig: signal.Signals,
                                                                    sigint_ignored: bool) -> None:
    prefix = f"RWTRAINSH{os.getpid()}_{sig.name}_{int(sigint_ignored)}_"
    disposition = signal.SIG_IGN if sigint_ignored else signal.SIG_DFL
    run_dir = tmp_path / "run"
    env = dict(os.environ, VARIANT="mlp", STEPS=str(10**9), WORKERS="2", ENVS="2", RUN_DIR=str(run_dir),
               TRAINER_CONFIG=str(trainer_yaml(tmp_path)), PREFIX=prefix, UAVNAV_LCM_URL=URL,
               ROLLOUT_WORKER=str(find_worker()))
    script = subprocess.Popen(["bash", str(ROOT / "scripts" / "train.sh")], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                              preexec_fn=lambda: signal.signal(signal.SIGINT, disposition))
    try:
        wait_for_updates(run_dir, [script])
        script.send_signal(sig)
        out, _ = script.communicate(timeout=120)
        assert processes_with(prefix) == [], "a trainer or worker outlived train.sh"
        trainer_log = (run_dir / "trainer.log").read_text()
        assert "SIGINT: stopped at update" in trainer_log, trainer_log[-3000:]  # train.sh forwards SIGINT
        assert_checkpoint_matches_the_log(run_dir)
        for i in (1, 2):
            log = (run_dir / f"worker_{i}.log").read_text()
            assert " done: " in log, log[-3000:]
        assert "train: stopping" in out, out[-3000:]
    finally:
        for pid in processes_with(prefix):
            os.kill(pid, signal.SIGKILL)
        if script.poll() is None:
            script.kill()
            script.wait()

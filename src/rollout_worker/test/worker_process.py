"""The built rollout_worker as the Python tests run it: where it is, a key for it, how it stops."""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path
from typing import Tuple

import pytest

from ppo_trainer import evaluate


def find_worker() -> Path:
    """The built rollout_worker (ppo_trainer.evaluate.find_worker: $ROLLOUT_WORKER or a devel
    space on CMAKE_PREFIX_PATH, which the test runner sources)."""
    try:
        return Path(evaluate.find_worker())
    except evaluate.EvaluationError as e:
        pytest.fail(str(e))


def new_key_file(tmp_path: Path) -> Path:
    """A fresh random 32-byte HMAC key, as hex, in tmp_path/hmac.key."""
    key_file = tmp_path / "hmac.key"
    key_file.write_text(os.urandom(32).hex())
    return key_file


def stop_worker(proc: subprocess.Popen) -> Tuple[str, str]:
    """Stops a worker with SIGINT (it ends and sends its episodes in flight), killing it if it has
    not exited after 30 s; returns its stdout ("" if not piped) and stderr."""
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return out or "", err or ""

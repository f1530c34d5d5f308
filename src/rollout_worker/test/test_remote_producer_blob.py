"""A producer on "another machine", on loopback (issue 8, 6): a rollout_worker whose file system
cannot see the trainer's directory trains with the trainer through policy_blob_piece messages.

The chroot-free equivalent of another host: the worker runs as user nobody (setpriv), and the
trainer's output directory lies under pytest's tmp_path, mode 0700 of root, so the announced path
cannot be opened by the worker. Its key file and working directory are a directory of its own.
The trainer (in this process: real torch, real LCM) sends every weight file in pieces
(`send_blob`); the worker reassembles them (`--weights_transport=blob`), checks the SHA-256 and
loads them, and must fly UPDATES + 1 versions, each trained on exactly (log-prob check). A second
worker as nobody with the path transport is the control: it must be refused every version
(permission denied) and adopt none.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Dict, List

from ppo_trainer.trainer import Trainer, TrainerConfig
from worker_process import find_worker

UPDATES = 3
NOBODY = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]


def test_a_worker_that_cannot_read_the_trainers_directory_trains_from_blob_pieces(tmp_path: Path) -> None:
    worker = find_worker()
    home = Path(tempfile.mkdtemp(prefix="uavnav_remote_"))  # the "other host": nobody's cwd and key
    try:
        home.chmod(0o755)
        key_file = home / "hmac.key"
        key_file.write_text(os.urandom(32).hex())
        key_file.chmod(0o644)
        run_dir = tmp_path / "trainer_host" / "run"
        run_dir.mkdir(parents=True)
        (tmp_path / "trainer_host").chmod(0o700)
        prefix = f"RWBLOB{os.getpid()}_"
        cfg = TrainerConfig(variant="mlp", out_dir=str(run_dir), key_file=str(key_file), channel_prefix=prefix,
                            steps_per_update=512, expected_producers=1, send_blob=True, resume=False,
                            progress_bar=False)
        trainer = Trainer(cfg)
        common = [f"--key_file={key_file}", f"--channel_prefix={prefix}", "--num_envs=4", "--status_period_s=0",
                  "--print_stats"]
        procs = [subprocess.Popen([*NOBODY, str(worker), *common, f"--producer_id={pid}", f"--seed={pid}",
                                   f"--weights_transport={transport}"],
                                  cwd=home, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
                 for pid, transport in ((1, "blob"), (2, "file"))]
        rows: List[Dict] = []
        deadline = time.monotonic() + 240
        try:
            trainer.run(max_updates=UPDATES, should_stop=lambda: time.monotonic() > deadline,
                        on_update=lambda r: rows.append(r.row))
            time.sleep(1.5)  # the last version's pieces and announces reach the workers
        finally:
            for p in procs:
                p.send_signal(signal.SIGINT)
            outs = [p.communicate(timeout=60) for p in procs]
            trainer.close()
        assert [p.returncode for p in procs] == [0, 0], [err[-2000:] for _, err in outs]
        assert len(rows) == UPDATES, [err[-2000:] for _, err in outs]
        blob, path = (json.loads(next(ln for ln in out.splitlines() if ln.startswith("STATS "))[6:]) for out, _ in outs)
        assert blob["blobs"] >= UPDATES + 1 and blob["adoptions"] >= UPDATES + 1 and blob["refusals"] == 0, blob
        assert max(r["max_log_prob_diff"] for r in rows) < 1e-4
        assert trainer.counters().producers[1].steps >= UPDATES * 512
        # The control: the announced path is not readable for the worker.
        assert path["adoptions"] == 0 and path["refusals"] >= 1 and path["blobs"] == 0, path
        assert "Permission denied" in outs[1][1], outs[1][1][-2000:]
        assert 2 not in trainer.counters().producers
    finally:
        shutil.rmtree(home, ignore_errors=True)

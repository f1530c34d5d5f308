"""C++ (uav_nav_lcm, Debian liblcm) <-> Python (lcm wheel) over a real LCM socket: a chunk
signed in C++ verifies and decodes in the trainer's intake; an announce signed in Python
verifies in the C++ receiver."""

import hashlib
import json
import os
import subprocess
import time

import numpy as np
import pytest

from ppo_trainer import lcm_codec as codec
from ppo_trainer.intake import LcmIntake

URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"


def find_probe() -> str:
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(":"):
        path = os.path.join(prefix, "lib", "uav_nav_lcm", "lcm_interop_probe")
        if prefix and os.access(path, os.X_OK):
            return path
    pytest.fail("lcm_interop_probe not built: build uav_nav_lcm and source its devel space")


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "key"
    path.write_text(os.urandom(32).hex())
    return str(path)


def prefix(tag: str) -> str:
    return f"I{os.getpid()}_{tag}_{time.monotonic_ns() % 10**9}_"


def test_cpp_signed_chunks_verify_and_decode_in_python(key_file):
    p = prefix("chunks")
    key = codec.read_key_file(key_file)
    session, steps = 31337, 70
    with LcmIntake(URL, key, codec.rollout_channel(p), session) as intake:
        out = subprocess.run([find_probe(), "chunks", URL, p, key_file, str(session), "5", "77", str(steps)],
                             capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, out.stderr
        assert json.loads(out.stdout.strip().splitlines()[-1])["published"] == 3
        deadline = time.monotonic() + 5
        while intake.queued() < 3 and time.monotonic() < deadline:
            time.sleep(0.01)
        chunks = [c for c, _ in intake.drain(current_version=3)]
        k = intake.counters()
    assert k.unattributed.bad_tag == 0 and k.unattributed.decode_failures == 0
    assert [c.n for c in chunks] == [32, 32, 6]
    assert [c.first_step for c in chunks] == [0, 32, 64]
    assert [c.sequence for c in chunks] == [0, 1, 2]
    t = np.arange(steps, dtype=np.float32)
    obs = np.concatenate([c.obs for c in chunks])
    np.testing.assert_array_equal(obs, t[:, None] + np.arange(371, dtype=np.float32)[None] / np.float32(1000))
    u = np.concatenate([c.u for c in chunks])
    np.testing.assert_allclose(u[:, 0], t / 100, rtol=1e-6)
    np.testing.assert_array_equal(np.concatenate([c.value for c in chunks]), t)
    np.testing.assert_array_equal(np.concatenate([c.log_prob for c in chunks]), -t)
    assert [float(c.lstm_h[0]) for c in chunks] == [0.0, 32.0, 64.0]
    assert [float(c.lstm_c[127]) for c in chunks] == [0.0, -32.0, -64.0]
    assert [c.bootstrap_value for c in chunks] == [32.0, 64.0, 1234.5]
    assert chunks[-1].end_reason == codec.END_TIME_LIMIT and chunks[-1].truncated[-1]
    assert chunks[-1].outcome == "timeout" and chunks[-1].end_position == (12.5, -0.75, 2.25)
    assert [c.end_outcome for c in chunks[:-1]] == [codec.OUTCOME_NONE] * 2
    assert (chunks[-1].end_layout, chunks[-1].end_movers) == (9, 6)
    assert [(c.end_layout, c.end_movers) for c in chunks[:-1]] == [(0, 0)] * 2
    assert {(c.producer_id, c.run_id, c.episode_id, c.policy_version) for c in chunks} == {(5, 77, 7, 3)}


def test_python_signed_announce_verifies_in_cpp_receiver(key_file):
    import lcm
    p = prefix("announce")
    key = codec.read_key_file(key_file)
    proc = subprocess.Popen([find_probe(), "announce", URL, p, key_file, "5", "10"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert json.loads(proc.stdout.readline())["ready"]
    channel = codec.policy_channel(p)
    sha = hashlib.sha256(b"weights").digest()
    good = codec.seal(key, channel, 99, codec.encode_announce(codec.Announce(
        version=4, sha256=sha, path="/tmp/w.uavw", training_step=8192, default_quota=10, quotas={5: 555, 6: 1})))
    lc = lcm.LCM(URL)
    lc.publish(channel, codec.seal(os.urandom(32), channel, 99, b"forged"))
    time.sleep(0.05)
    lc.publish(channel, good)
    out, err = proc.communicate(timeout=15)
    assert proc.returncode == 0, err
    got = json.loads(out.strip().splitlines()[-1])
    assert got == {"session": 99, "version": 4, "sha256": sha.hex(), "path": "/tmp/w.uavw", "quota": 555,
                   "training_step": 8192, "bad_tag": 1, "decode_failures": 0}

"""The replay CLI: reproduces a file's reference outputs and refuses malformed inputs."""

import numpy as np
import pytest
import torch

from ppo_trainer import export, replay
from ppo_trainer.weights import REF_INPUTS, REF_OUTPUTS, read_weight_file

torch.set_num_threads(1)


@pytest.fixture(scope="module", params=[("dual", "gate"), ("transformer", None)], ids=["dual-gate", "transformer"])
def exported(request, tmp_path_factory):
    variant, fusion = request.param
    d = tmp_path_factory.mktemp("r")
    path = str(d / "p.uavw")
    args = ["--variant", variant, "--init", "random", "--seed", "5", "--out", path]
    if fusion:
        args += ["--fusion", fusion]
    assert export.main(args) == 0
    return path, d, read_weight_file(path)


def test_replay_of_reference_inputs_reproduces_stored_outputs(exported):
    path, d, wf = exported
    np.save(d / "in.npy", wf.tensors[REF_INPUTS])
    assert replay.main([path, str(d / "in.npy"), str(d / "out.npy")]) == 0
    out = np.load(d / "out.npy")
    want = wf.tensors[REF_OUTPUTS]
    assert out.dtype == np.float32 and out.shape == want.shape == (168, 10)
    assert np.array_equal(np.isnan(out), np.isnan(want))
    assert np.nanmax(np.abs(out - want)) <= 1e-6


def test_replay_without_a_start_in_row_0_begins_a_fresh_episode(exported):
    path, d, wf = exported
    x = wf.tensors[REF_INPUTS].copy()
    x[0, 0] = 0.0
    np.save(d / "in0.npy", x)
    assert replay.main([path, str(d / "in0.npy"), str(d / "out0.npy")]) == 0
    assert np.nanmax(np.abs(np.load(d / "out0.npy") - wf.tensors[REF_OUTPUTS])) <= 1e-6


def test_replay_outputs_change_when_a_start_flag_moves(exported):
    path, d, wf = exported
    x = wf.tensors[REF_INPUTS].copy()
    x[136, 0] = 0.0
    np.save(d / "moved.npy", x)
    assert replay.main([path, str(d / "moved.npy"), str(d / "moved_out.npy")]) == 0
    out = np.load(d / "moved_out.npy")
    want = wf.tensors[REF_OUTPUTS]
    assert np.nanmax(np.abs(out[:136] - want[:136])) <= 1e-6
    assert np.abs(out[136:, 8] - want[136:, 8]).max() > 1e-4


@pytest.mark.parametrize("make,message", [
    (lambda x: x.astype(np.float64), "must be float32"),
    (lambda x: x[:, :371], r"must have shape \(T >= 1, 372\)"),
    (lambda x: x[0], r"must have shape"),
    (lambda x: np.where(np.arange(len(x))[:, None] == 3, 0.5, x).astype(np.float32), "row 3 has 0.5"),
    (lambda x: np.where((np.arange(len(x)) == 7)[:, None] & (np.arange(372) == 42)[None], np.nan, x)
     .astype(np.float32), "non-finite value nan at row 7, column 42"),
], ids=["float64", "columns", "1d", "start-flag", "nan"])
def test_replay_refuses_bad_inputs_with_a_clear_message(exported, capsys, make, message):
    path, d, wf = exported
    np.save(d / "bad.npy", make(wf.tensors[REF_INPUTS]))
    assert replay.main([path, str(d / "bad.npy"), str(d / "bad_out.npy")]) == 2
    assert capsys.readouterr().err.startswith("replay: ")
    with pytest.raises(replay.ReplayInputError, match=message):
        replay.replay_file(path, str(d / "bad.npy"), str(d / "bad_out.npy"))
    assert not (d / "bad_out.npy").exists()


def test_replay_refuses_a_damaged_weight_file(exported, tmp_path, capsys):
    path, _, wf = exported
    with open(path, "rb") as f:
        data = bytearray(f.read())
    data[-40] ^= 0x01
    broken = tmp_path / "broken.uavw"
    broken.write_bytes(bytes(data))
    np.save(tmp_path / "in.npy", wf.tensors[REF_INPUTS])
    assert replay.main([str(broken), str(tmp_path / "in.npy"), str(tmp_path / "out.npy")]) == 2
    assert "SHA-256 mismatch" in capsys.readouterr().err

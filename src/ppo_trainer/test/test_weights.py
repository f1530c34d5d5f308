"""Weight file: export -> read round trip, and the reader refusing every kind of damage."""

import hashlib
import json
import os
import struct

import numpy as np
import pytest
import torch

from ppo_trainer import checkpoint, export
from ppo_trainer.model import PolicyConfig, PolicyNet
from ppo_trainer.weights import (MAGIC, REF_INPUTS, REF_OUTPUTS, WeightFileError, decode_weight_file,
                                 read_weight_file, reference_inputs, reference_layout, write_bytes_atomic,
                                 write_weight_file)

torch.set_num_threads(1)
CASES = [("mlp", None), ("lstm", None), ("transformer", None), ("dual", "gate"), ("dual", "sum"),
         ("dual", "concat")]


@pytest.fixture(scope="module")
def dual_file(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("w") / "dual.uavw")
    assert export.main(["--variant", "dual", "--fusion", "gate", "--init", "random", "--seed", "0",
                        "--out", path]) == 0
    with open(path, "rb") as f:
        return path, f.read()


def split(data: bytes):
    """(header dict, tensor bytes) of a file."""
    _, _, n = struct.unpack_from("<8sII", data, 0)
    return json.loads(data[16:16 + n]), data[16 + n:-32]


def assemble(header: dict, payload: bytes, magic: bytes = MAGIC, version: int = 1) -> bytes:
    text = json.dumps(header).encode()
    body = struct.pack("<8sII", magic, version, len(text)) + text + payload
    return body + hashlib.sha256(body).digest()


def tensor_slice(header: dict, name: str):
    for e in header["tensors"]:
        if e["name"] == name:
            return e["offset"], 4 * int(np.prod(e["shape"]))
    raise KeyError(name)


@pytest.mark.parametrize("variant,fusion", CASES)
def test_export_read_round_trip_keeps_tensors_and_header(tmp_path, variant, fusion):
    path = str(tmp_path / "p.uavw")
    model = export.build_model(variant, fusion, "random", seed=3, window=64)
    sha = write_weight_file(path, model, policy_version=7, training_step=12345, reference_seed=3)
    wf = read_weight_file(path)
    with open(path, "rb") as f:
        assert hashlib.sha256(f.read()[:-32]).hexdigest() == sha == wf.sha256
    state = model.state_dict()
    assert set(wf.tensors) == set(state) | {REF_INPUTS, REF_OUTPUTS}
    for name, t in state.items():
        assert np.array_equal(wf.tensors[name], t.numpy()), name
    h = wf.header
    assert (h["variant"], h["fusion"], h["policy_version"], h["training_step"]) == (variant, fusion, 7, 12345)
    assert h["window"] == 64 and h["t_max"] == 600 and h["action_limits"] == [3.0, 1.0, 1.0, 1.0]
    rows, starts = reference_layout(64)
    ref_in = wf.tensors[REF_INPUTS]
    assert ref_in.shape == (rows, 372) and rows == 168
    assert np.flatnonzero(ref_in[:, 0]).tolist() == starts == [0, 136]
    ref_out = wf.tensors[REF_OUTPUTS]
    assert np.isnan(ref_out[:, 9]).all() == (fusion != "gate")
    loaded = wf.to_model()
    for name, t in loaded.state_dict().items():
        assert torch.equal(t, state[name]), name


def test_reference_inputs_look_like_observations():
    x = reference_inputs(PolicyConfig(), seed=0)[:, 1:]
    assert x.dtype == np.float32
    assert x[:, :360].min() >= 0.0 and x[:, :360].max() <= 1.0
    assert 0.05 < x[:, :360].mean() < 0.95 and (x[:, :360] == 1.0).mean() < 0.9
    assert np.abs(x[:, 360:363]).max() <= 1.0
    assert np.allclose(np.linalg.norm(x[:, 363:366], axis=1), 1.0, atol=1e-6)
    # The goal offset (30, 2, 2 m per unit, clipped): ahead, and varied sideways and in height.
    assert np.abs(x[:, 366:369]).max() <= 1.0 and (x[:, 366] > 0).all()
    assert x[:, 367].std() > 0.05 and x[:, 368].std() > 0.01
    assert (0.0 < x[:, 369]).all() and (x[:, 369] <= 1.0).all()
    assert (0.05 < x[:, 370]).all() and (x[:, 370] < 0.65).all()
    assert not np.array_equal(reference_inputs(PolicyConfig(), seed=1), reference_inputs(PolicyConfig(), seed=0))


def test_random_init_exercises_normalisation_and_clamp(dual_file):
    wf = read_weight_file(dual_file[0])
    assert 0.0 < wf.tensors["obs_mean"].min() and wf.tensors["obs_mean"].max() < 0.2
    assert 0.7 < wf.tensors["obs_std"].min() and wf.tensors["obs_std"].max() < 1.1
    assert np.abs(wf.tensors["lstm.bias_hh_l0"]).min() > 0.0
    assert np.abs(wf.tensors["transformer.layers.1.norm1.bias"]).min() > 0.0
    assert wf.tensors[REF_OUTPUTS][0, 4:8].tolist() == [-0.5, pytest.approx(-0.3), -5.0, 0.0]


def test_reader_rejects_flipped_bit_in_tensor_data(dual_file):
    _, data = dual_file
    header, _ = split(data)
    off, _ = tensor_slice(header, "lstm.weight_hh_l0")
    header_len = struct.unpack_from("<I", data, 12)[0]
    bad = bytearray(data)
    bad[16 + header_len + off + 5] ^= 0x10
    with pytest.raises(WeightFileError, match="SHA-256 mismatch"):
        decode_weight_file(bytes(bad))


def test_reader_rejects_flipped_bit_in_header(dual_file):
    _, data = dual_file
    pos = data.index(b'"policy_version": 0') + len(b'"policy_version": ')
    bad = bytearray(data)
    bad[pos] ^= 0x01  # "0" -> "1": still valid JSON, only the hash can tell
    with pytest.raises(WeightFileError, match="SHA-256 mismatch"):
        decode_weight_file(bytes(bad))


def test_reader_rejects_flipped_bit_in_stored_hash(dual_file):
    bad = bytearray(dual_file[1])
    bad[-1] ^= 0x80
    with pytest.raises(WeightFileError, match="SHA-256 mismatch"):
        decode_weight_file(bytes(bad))


@pytest.mark.parametrize("cut", [1, 32, 1000])
def test_reader_rejects_truncation(dual_file, cut):
    with pytest.raises(WeightFileError, match="file size"):
        decode_weight_file(dual_file[1][:-cut])


def test_reader_rejects_trailing_bytes(dual_file):
    with pytest.raises(WeightFileError, match="file size"):
        decode_weight_file(dual_file[1] + b"\0")


def test_reader_rejects_tiny_file():
    with pytest.raises(WeightFileError, match="too short"):
        decode_weight_file(b"UAVDMPW1")


def test_reader_rejects_wrong_magic(dual_file):
    with pytest.raises(WeightFileError, match="bad magic"):
        decode_weight_file(b"UAVDMPW0" + dual_file[1][8:])


def test_reader_rejects_other_version(dual_file):
    header, payload = split(dual_file[1])
    with pytest.raises(WeightFileError, match="format version 2"):
        decode_weight_file(assemble(header, payload, version=2))


def test_reader_names_the_file_in_errors(tmp_path, dual_file):
    path = tmp_path / "broken.uavw"
    path.write_bytes(dual_file[1][:-7])
    with pytest.raises(WeightFileError, match="broken.uavw: file size"):
        read_weight_file(str(path))


def test_reader_rejects_missing_and_mistyped_header_keys(dual_file):
    header, payload = split(dual_file[1])
    h = dict(header)
    del h["created_by"]
    with pytest.raises(WeightFileError, match=r"missing key\(s\) \['created_by'\]"):
        decode_weight_file(assemble(h, payload))
    h = dict(header, window="64")
    with pytest.raises(WeightFileError, match="'window' must be a int"):
        decode_weight_file(assemble(h, payload))
    h = dict(header, policy_version=True)
    with pytest.raises(WeightFileError, match="'policy_version' must be a int"):
        decode_weight_file(assemble(h, payload))
    h = dict(header, fusion=None)
    with pytest.raises(WeightFileError, match="fusion None is not one of"):
        decode_weight_file(assemble(h, payload))
    h = dict(header, extra=1)
    with pytest.raises(WeightFileError, match="unknown key"):
        decode_weight_file(assemble(h, payload))


def test_reader_rejects_missing_tensor(dual_file):
    header, payload = split(dual_file[1])
    off, size = tensor_slice(header, "gate.bias")
    h = json.loads(json.dumps(header))
    h["tensors"] = [e for e in h["tensors"] if e["name"] != "gate.bias"]
    for e in h["tensors"]:
        if e["offset"] > off:
            e["offset"] -= size
    with pytest.raises(WeightFileError, match="tensor 'gate.bias' is missing"):
        decode_weight_file(assemble(h, payload[:off] + payload[off + size:]))


def test_reader_rejects_wrong_shape_naming_both(dual_file):
    header, payload = split(dual_file[1])
    h = json.loads(json.dumps(header))
    for e in h["tensors"]:
        if e["name"] == "proj_lstm.weight":
            e["shape"] = [64, 256]
    with pytest.raises(WeightFileError, match=r"'proj_lstm.weight': expected shape \[128, 128\], found \[64, 256\]"):
        decode_weight_file(assemble(h, payload))


def test_reader_rejects_unexpected_tensor(dual_file):
    header, payload = split(dual_file[1])
    h = json.loads(json.dumps(header))
    h["tensors"].append({"name": "fuse.bias", "shape": [128], "offset": len(payload)})
    with pytest.raises(WeightFileError, match=r"unexpected tensor\(s\) \['fuse.bias'\]"):
        decode_weight_file(assemble(h, payload + bytes(512)))


def test_reader_rejects_gap_in_offsets(dual_file):
    header, payload = split(dual_file[1])
    h = json.loads(json.dumps(header))
    h["tensors"][3]["offset"] += 4
    with pytest.raises(WeightFileError, match="is not contiguous"):
        decode_weight_file(assemble(h, payload))


def test_reader_rejects_non_finite_weight(dual_file):
    header, payload = split(dual_file[1])
    off, _ = tensor_slice(header, "critic.weight")
    bad = bytearray(payload)
    bad[off + 8:off + 12] = struct.pack("<f", float("inf"))
    with pytest.raises(WeightFileError, match="'critic.weight': non-finite value inf at \\[0, 2\\]"):
        decode_weight_file(assemble(header, bytes(bad)))


def test_reader_rejects_reference_mismatch_naming_row_and_column(dual_file):
    header, payload = split(dual_file[1])
    off, _ = tensor_slice(header, REF_OUTPUTS)
    bad = bytearray(payload)
    pos = off + 4 * (150 * 10 + 8)  # row 150, value column
    (v,) = struct.unpack_from("<f", bad, pos)
    struct.pack_into("<f", bad, pos, v + 1e-3)
    with pytest.raises(WeightFileError, match="reference replay differs at row 150, column 8"):
        decode_weight_file(assemble(header, bytes(bad)))
    # A model tensor changed with the reference left alone is caught the same way.
    off, _ = tensor_slice(header, "transformer.layers.1.linear2.bias")
    bad = bytearray(payload)
    (v,) = struct.unpack_from("<f", bad, off)
    struct.pack_into("<f", bad, off, v + 0.05)
    with pytest.raises(WeightFileError, match="reference replay differs"):
        decode_weight_file(assemble(header, bytes(bad)))
    assert decode_weight_file(assemble(header, bytes(bad)), verify_reference=False).header["variant"] == "dual"


def test_reader_rejects_nan_gate_in_gated_reference(dual_file):
    header, payload = split(dual_file[1])
    off, _ = tensor_slice(header, REF_OUTPUTS)
    bad = bytearray(payload)
    struct.pack_into("<f", bad, off + 4 * 9, float("nan"))
    with pytest.raises(WeightFileError, match="row 0, column 9"):
        decode_weight_file(assemble(header, bytes(bad)))


def test_atomic_write_replaces_whole_file_and_leaves_no_temp(tmp_path):
    path = tmp_path / "w.uavw"
    path.write_bytes(b"old")
    write_bytes_atomic(str(path), b"new contents")
    assert path.read_bytes() == b"new contents"
    assert os.listdir(tmp_path) == ["w.uavw"]
    assert (path.stat().st_mode & 0o777) == 0o644


def test_atomic_write_keeps_old_file_when_rename_fails(tmp_path, monkeypatch):
    path = tmp_path / "w.uavw"
    path.write_bytes(b"old")

    def fail(src, dst):
        raise OSError("disk gone")
    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk gone"):
        write_bytes_atomic(str(path), b"new")
    assert path.read_bytes() == b"old"
    assert os.listdir(tmp_path) == ["w.uavw"]


def test_export_from_checkpoint_keeps_trained_weights(tmp_path):
    torch.manual_seed(4)
    model = PolicyNet(PolicyConfig(variant="lstm", window=16))
    with torch.no_grad():
        model.critic.bias.fill_(0.25)
        model.obs_std.fill_(2.0)
    path = str(tmp_path / "c.pt")
    checkpoint.save(path, {**checkpoint.model_state(model, 3, 999), "optimizer": {"lr": 3e-4}})
    out = str(tmp_path / "c.uavw")
    assert export.main(["--checkpoint", path, "--out", out]) == 0
    wf = read_weight_file(out)
    assert (wf.header["variant"], wf.header["window"], wf.header["policy_version"],
            wf.header["training_step"]) == ("lstm", 16, 3, 999)
    assert wf.tensors["critic.bias"].tolist() == [0.25]
    assert np.array_equal(wf.tensors["lstm.weight_hh_l0"], model.lstm.weight_hh_l0.detach().numpy())


def test_export_refuses_fusion_for_single_branch(tmp_path, capsys):
    assert export.main(["--variant", "lstm", "--fusion", "gate", "--out", str(tmp_path / "x")]) == 2
    assert "dual variant only" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("variant,fusion", CASES)
def test_sequence_form_reference_equals_the_stream_and_passes_the_reader(tmp_path, variant, fusion):
    from ppo_trainer.model import replay_sequence, replay_stream
    from ppo_trainer.weights import encode_weight_file
    # t_max below the reference length: the stream resets its memory inside the sequence.
    torch.manual_seed(4)
    model = PolicyNet(PolicyConfig(variant=variant, fusion=fusion, t_max=50))
    export.randomise_for_parity(model, 4)
    model.eval()
    x = reference_inputs(model.config, seed=2)
    stream, seq = replay_stream(model, x), replay_sequence(model, x)
    assert np.array_equal(np.isnan(stream), np.isnan(seq))
    assert np.nanmax(np.abs(stream - seq)) <= 1e-5
    data = encode_weight_file(model, 3, 99, reference_seed=2, reference_form="sequence")
    wf = decode_weight_file(data)  # the reader replays the streaming form
    assert np.array_equal(wf.tensors[REF_OUTPUTS], seq, equal_nan=True)
    with pytest.raises(ValueError, match="reference_form"):
        encode_weight_file(model, reference_form="fast")


def test_files_name_their_observation_version_and_the_previously_shipped_v3_file_still_reads(tmp_path, dual_file):
    header, _ = split(dual_file[1])
    assert header["obs_version"] == 4  # new models: the log-range lidar
    path = str(tmp_path / "v3.uavw")
    write_weight_file(path, PolicyNet(PolicyConfig(obs_version=3)), reference_seed=1)
    assert read_weight_file(path).to_model().config.obs_version == 3
    # The file shipped until the eleventh session (Z4 version 150, docs/training.md).
    previous = os.path.join(os.path.dirname(__file__), "..", "..", "..", "results", "dual_gate_z4_v150_obs3.uavw")
    assert read_weight_file(previous).to_model().config.obs_version == 3
    with pytest.raises(ValueError, match="obs_version must be 3 to 4"):
        PolicyConfig(obs_version=5)


def test_observation_v1_file_from_the_first_runs_is_refused_naming_both_versions():
    # results/dual_static_1m_v471.uavw was trained on the 369-float v1 observation.
    path = os.path.join(os.path.dirname(__file__), "..", "..", "..", "results", "dual_static_1m_v471.uavw")
    with pytest.raises(WeightFileError, match="observation version 1, this reader reads versions 3 to 4"):
        read_weight_file(path)


def test_observation_v2_file_of_the_previous_session_is_refused_naming_both_versions():
    # results/mlp_control_run/ holds weights trained on the v2 observation (unit goal vector).
    path = os.path.join(os.path.dirname(__file__), "..", "..", "..", "results", "mlp_control_run", "mlp_control_1m2.uavw")
    with pytest.raises(WeightFileError, match="observation version 2, this reader reads versions 3 to 4"):
        read_weight_file(path)

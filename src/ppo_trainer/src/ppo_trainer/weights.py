"""Writer and reader of the policy weight file (docs/weight_format.md, DESIGN 4.6).

The writer embeds reference sequences and their expected outputs from the streaming model and
replaces the file atomically. The reader checks everything the C++ loader checks, in the same
order, and raises `WeightFileError` naming the fault.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import struct
import tempfile
from dataclasses import dataclass
from typing import Any, Dict, List, Tuple

import numpy as np
import torch

from ppo_trainer import __version__
from ppo_trainer.model import (FUSIONS, OUTPUT_COLUMNS, VARIANTS, PolicyConfig, PolicyNet, replay_sequence,
                               replay_stream)
from ppo_trainer.observation import GOAL_OFFSET_SCALE_M, OBS_DIM, OBS_VERSION, OLDEST_OBS_VERSION

MAGIC = b"UAVDMPW1"
FORMAT_VERSION = 1
PREAMBLE = struct.Struct("<8sII")  # magic, format_version, header_length
SHA_BYTES = 32
REF_INPUTS = "reference.inputs"
REF_OUTPUTS = "reference.outputs"
DEFAULT_TOLERANCE = 1e-4
REFERENCE_FORMS = {"stream": replay_stream, "sequence": replay_sequence}
# Header keys and what they hold, in the order the writer emits them.
_INT, _NUM, _STR = "int", "number", "string"
HEADER_KEYS: Tuple[Tuple[str, str], ...] = (
    ("variant", _STR), ("fusion", "string|null"), ("obs_version", _INT), ("obs_dim", _INT), ("act_dim", _INT),
    ("encoder_sizes", "int list"), ("lstm_hidden", _INT), ("d_model", _INT), ("n_heads", _INT),
    ("ff_dim", _INT), ("n_layers", _INT), ("window", _INT), ("t_max", _INT),
    ("layer_norm_eps", _NUM), ("obs_clip", _NUM), ("log_std_min", _NUM), ("log_std_max", _NUM),
    ("action_limits", "number list"), ("policy_version", _INT), ("training_step", _INT),
    ("created_by", _STR), ("tensors", "tensor list"), ("reference", "reference object"),
)
_CONFIG_KEYS = ("variant", "fusion", "obs_version", "obs_dim", "act_dim", "encoder_sizes", "lstm_hidden", "d_model",
                "n_heads", "ff_dim", "n_layers", "window", "t_max", "layer_norm_eps", "obs_clip",
                "log_std_min", "log_std_max", "action_limits")


class WeightFileError(ValueError):
    """A weight file that must not be used; the message names the fault."""


@dataclass
class WeightFile:
    header: Dict[str, Any]
    tensors: Dict[str, np.ndarray]
    sha256: str

    @property
    def config(self) -> PolicyConfig:
        return PolicyConfig.from_dict({k: self.header[k] for k in _CONFIG_KEYS})

    def to_model(self) -> PolicyNet:
        model = PolicyNet(self.config)
        state = {k: torch.from_numpy(v.copy()) for k, v in self.tensors.items()
                 if k not in (REF_INPUTS, REF_OUTPUTS)}
        model.load_state_dict(state, strict=True)
        return model.eval()


# ----- reference sequences -----
def reference_layout(window: int) -> Tuple[int, List[int]]:
    """T = 2W + 40 rows with episode starts at rows 0 and 2W + 8 (docs/weight_format.md)."""
    return 2 * window + 40, [0, 2 * window + 8]


def _corridor_scan(y_m: float, yaw_rad: float, obstacles: np.ndarray, x_m: float,
                   rng: np.random.Generator, half_width_m: float = 2.0, range_max_m: float = 5.0) -> np.ndarray:
    """360 one-degree ranges / range_max in a corridor along +x with round obstacles."""
    ang = -math.pi + np.arange(360) * (2 * math.pi / 360) + yaw_rad
    dx, dy = np.cos(ang), np.sin(ang)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_wall = np.where(dy > 1e-9, (half_width_m - y_m) / dy,
                          np.where(dy < -1e-9, (-half_width_m - y_m) / dy, np.inf))
    best = t_wall
    for ox, oy, r in obstacles:
        px, py = ox - x_m, oy - y_m
        b = px * dx + py * dy
        disc = b * b - (px * px + py * py - r * r)
        hit = (disc >= 0) & (b > 0)
        t = np.where(hit, b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
        best = np.minimum(best, np.where(t > 0, t, np.inf))
    ranges = best + rng.normal(0.0, 0.01, 360)
    return np.clip(np.nan_to_num(ranges / range_max_m, nan=1.0, posinf=1.0), 0.0, 1.0)


def reference_inputs(config: PolicyConfig, seed: int = 0) -> np.ndarray:
    """(T, 1 + obs_dim) float32 that look like real observations (DESIGN 4.2): ranges in [0, 1]
    from a corridor with obstacles, small velocities, a unit gravity vector, a goal offset."""
    if config.obs_dim != OBS_DIM:
        raise ValueError(f"reference observations are the observation's {OBS_DIM} floats, "
                         f"got obs_dim {config.obs_dim}")
    rng = np.random.default_rng(seed)
    rows, starts = reference_layout(config.window)
    out = np.zeros((rows, 1 + config.obs_dim), dtype=np.float32)
    dt_s = 0.05
    for k, first in enumerate(starts):
        last = starts[k + 1] if k + 1 < len(starts) else rows
        pos = np.array([0.0, rng.uniform(-1.0, 1.0), rng.uniform(0.8, 1.5)])
        goal = np.array([rng.uniform(20.0, 28.0), rng.uniform(-1.5, 1.5), rng.uniform(0.8, 1.5)])
        obstacles = np.column_stack([rng.uniform(2.0, 25.0, 6), rng.uniform(-1.8, 1.8, 6),
                                     rng.uniform(0.15, 0.4, 6)])
        vel = np.array([1.0, 0.0, 0.0])
        yaw = roll = pitch = 0.0
        for t in range(first, last):
            vel = np.clip(vel + rng.normal(0.0, [0.15, 0.08, 0.05]), [-0.5, -0.8, -0.5], [2.5, 0.8, 0.5])
            yaw = float(np.clip(yaw + rng.normal(0.0, 0.03), -0.6, 0.6))
            roll = float(np.clip(0.8 * roll + rng.normal(0.0, 0.03), -0.3, 0.3))
            pitch = float(np.clip(0.8 * pitch + rng.normal(0.0, 0.03), -0.3, 0.3))
            gravity = np.array([math.sin(pitch), -math.sin(roll) * math.cos(pitch),
                                -math.cos(roll) * math.cos(pitch)])
            c, s = math.cos(yaw), math.sin(yaw)
            rel_world = goal - pos
            rel_body = np.array([c * rel_world[0] + s * rel_world[1], -s * rel_world[0] + c * rel_world[1],
                                 rel_world[2]])
            out[t, 0] = 1.0 if t == first else 0.0
            out[t, 1:361] = _corridor_scan(pos[1], yaw, obstacles, pos[0], rng)
            out[t, 361:364] = vel / np.asarray(config.action_limits[:3])
            out[t, 364:367] = gravity / np.linalg.norm(gravity)
            dist = float(np.linalg.norm(rel_body))
            out[t, 367:370] = np.clip(rel_body / np.asarray(GOAL_OFFSET_SCALE_M), -1.0, 1.0)
            out[t, 370] = min(dist, 30.0) / 30.0
            out[t, 371] = pos[2] / 5.0
            pos = pos + dt_s * np.array([c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]])
            pos[1] = float(np.clip(pos[1], -1.7, 1.7))
            pos[2] = float(np.clip(pos[2], 0.3, 3.0))
    return out


@functools.lru_cache(maxsize=4)
def _cached_reference_inputs(config_json: str, seed: int) -> np.ndarray:
    """reference_inputs, made once per model configuration and seed (the same every export)."""
    arr = reference_inputs(PolicyConfig.from_dict(json.loads(config_json)), seed)
    arr.setflags(write=False)
    return arr


# ----- writing -----
def _tensor_arrays(model: PolicyNet) -> List[Tuple[str, np.ndarray]]:
    return [(name, t.detach().cpu().to(torch.float32).contiguous().numpy())
            for name, t in model.state_dict().items()]


def encode_weight_file(model: PolicyNet, policy_version: int = 0, training_step: int = 0,
                       reference_seed: int = 0, tolerance: float = DEFAULT_TOLERANCE,
                       reference_form: str = "stream") -> bytes:
    """The whole file as bytes. reference_form "stream": the reference outputs come from the
    streaming model, the algorithm the C++ core mirrors (parity files); "sequence": from the
    full-sequence form in one pass, the form the trainer trains, equal to the streaming form
    within 1e-5 (test_model.py) at a tenth of the cost (the trainer exports every update)."""
    if policy_version < 0 or training_step < 0:
        raise ValueError("policy_version and training_step are unsigned")
    if reference_form not in REFERENCE_FORMS:
        raise ValueError(f"reference_form must be one of {sorted(REFERENCE_FORMS)}, got {reference_form!r}")
    c = model.config
    was_training = model.training
    model.eval()
    ref_in = _cached_reference_inputs(json.dumps(c.to_dict(), sort_keys=True), reference_seed)
    ref_out = REFERENCE_FORMS[reference_form](model, ref_in)
    model.train(was_training)
    arrays = _tensor_arrays(model) + [(REF_INPUTS, ref_in), (REF_OUTPUTS, ref_out)]
    entries, offset = [], 0
    for name, arr in arrays:
        entries.append({"name": name, "shape": list(arr.shape), "offset": offset})
        offset += 4 * arr.size
    header: Dict[str, Any] = {k: v for k, v in c.to_dict().items() if k in _CONFIG_KEYS}
    header.update({"policy_version": int(policy_version), "training_step": int(training_step),
                   "created_by": f"ppo_trainer {__version__}", "tensors": entries,
                   "reference": {"inputs": REF_INPUTS, "outputs": REF_OUTPUTS, "tolerance": float(tolerance)}})
    header = {k: header[k] for k, _ in HEADER_KEYS}
    text = json.dumps(header, allow_nan=False).encode("utf-8")
    body = b"".join([PREAMBLE.pack(MAGIC, FORMAT_VERSION, len(text)), text] +
                    [np.ascontiguousarray(arr, dtype="<f4").tobytes() for _, arr in arrays])
    return body + hashlib.sha256(body).digest()


def write_bytes_atomic(path: str, data: bytes) -> None:
    """Temp file in the same directory, fsync, os.replace: readers see the old or the new file."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp_", suffix=".uavw", dir=directory)
    try:
        # mkstemp makes the file 0600; the policy node may run as another user.
        os.fchmod(fd, 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def write_weight_file(path: str, model: PolicyNet, policy_version: int = 0, training_step: int = 0,
                      reference_seed: int = 0) -> str:
    """Writes the file atomically; returns its SHA-256 (hex) as announced over LCM."""
    data = encode_weight_file(model, policy_version, training_step, reference_seed)
    write_bytes_atomic(path, data)
    return data[-SHA_BYTES:].hex()


# ----- reading -----
def _reject_constant(name: str) -> Any:
    raise WeightFileError(f"header: JSON constant {name} is not allowed")


def _unique_keys(pairs: List[Tuple[str, Any]]) -> Dict[str, Any]:
    out: Dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise WeightFileError(f"header: duplicate key {k!r}")
        out[k] = v
    return out


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return (_is_int(v) or isinstance(v, float)) and math.isfinite(v)


def _check_type(key: str, kind: str, v: Any) -> None:
    ok = {
        _INT: lambda: _is_int(v),
        _NUM: lambda: _is_num(v),
        _STR: lambda: isinstance(v, str),
        "string|null": lambda: v is None or isinstance(v, str),
        "int list": lambda: isinstance(v, list) and all(_is_int(x) for x in v),
        "number list": lambda: isinstance(v, list) and all(_is_num(x) for x in v),
        "tensor list": lambda: isinstance(v, list),
        "reference object": lambda: isinstance(v, dict),
    }[kind]()
    if not ok:
        raise WeightFileError(f"header: {key!r} must be a {kind}, found {json.dumps(v)[:80]}")


def _check_header(header: Any) -> PolicyConfig:
    if not isinstance(header, dict):
        raise WeightFileError("header: JSON is not an object")
    obs_version = header.get("obs_version", 1)  # files from before the layout was versioned
    if not (_is_int(obs_version) and OLDEST_OBS_VERSION <= obs_version <= OBS_VERSION):
        raise WeightFileError(f"header: observation version {obs_version}, this reader reads versions "
                              f"{OLDEST_OBS_VERSION} to {OBS_VERSION} (docs/design.md, observation): "
                              f"retrain for version {OBS_VERSION}")
    expected = [k for k, _ in HEADER_KEYS]
    missing = [k for k in expected if k not in header]
    if missing:
        raise WeightFileError(f"header: missing key(s) {missing}")
    unknown = sorted(set(header) - set(expected))
    if unknown:
        raise WeightFileError(f"header: unknown key(s) {unknown}")
    for key, kind in HEADER_KEYS:
        _check_type(key, kind, header[key])
    if header["variant"] not in VARIANTS:
        raise WeightFileError(f"header: variant {header['variant']!r} is not one of {VARIANTS}")
    if header["variant"] == "dual" and header["fusion"] not in FUSIONS:
        raise WeightFileError(f"header: fusion {header['fusion']!r} is not one of {FUSIONS} for dual")
    if header["variant"] != "dual" and header["fusion"] is not None:
        raise WeightFileError(f"header: fusion must be null for {header['variant']!r}")
    for key in ("policy_version", "training_step"):
        if header[key] < 0:
            raise WeightFileError(f"header: {key} must be unsigned, found {header[key]}")
    ref = header["reference"]
    if set(ref) != {"inputs", "outputs", "tolerance"} or ref.get("inputs") != REF_INPUTS \
            or ref.get("outputs") != REF_OUTPUTS or not _is_num(ref.get("tolerance")) or ref["tolerance"] <= 0:
        raise WeightFileError(f"header: reference must be {{inputs: {REF_INPUTS!r}, outputs: {REF_OUTPUTS!r}, "
                              f"tolerance: > 0}}, found {json.dumps(ref)[:120]}")
    try:
        return PolicyConfig.from_dict({k: header[k] for k in _CONFIG_KEYS})
    except ValueError as err:
        raise WeightFileError(f"header: inconsistent sizes: {err}") from None


def _check_tensor_table(header: Dict[str, Any], config: PolicyConfig) -> List[Tuple[str, Tuple[int, ...], int]]:
    expected = {name: tuple(t.shape) for name, t in PolicyNet(config).state_dict().items()}
    table = []
    for i, entry in enumerate(header["tensors"]):
        if not isinstance(entry, dict) or set(entry) != {"name", "shape", "offset"} \
                or not isinstance(entry["name"], str) or not isinstance(entry["shape"], list) \
                or not all(_is_int(s) and s >= 0 for s in entry["shape"]) or not _is_int(entry["offset"]):
            raise WeightFileError(f"tensors[{i}]: must be {{name: string, shape: [unsigned], offset: int}}, "
                                  f"found {json.dumps(entry)[:120]}")
        table.append((entry["name"], tuple(entry["shape"]), entry["offset"]))
    seen = set()
    for name, _, _ in table:
        if name in seen:
            raise WeightFileError(f"tensor {name!r} appears more than once")
        seen.add(name)
    for name in expected:
        if name not in seen:
            raise WeightFileError(f"tensor {name!r} is missing")
    for name in (REF_INPUTS, REF_OUTPUTS):
        if name not in seen:
            raise WeightFileError(f"tensor {name!r} is missing")
    found = {name: shape for name, shape, _ in table}
    for name, shape in expected.items():
        if found[name] != shape:
            raise WeightFileError(f"tensor {name!r}: expected shape {list(shape)}, found {list(found[name])}")
    unexpected = sorted(seen - set(expected) - {REF_INPUTS, REF_OUTPUTS})
    if unexpected:
        raise WeightFileError(f"unexpected tensor(s) {unexpected} for variant {config.variant!r}")
    rows = found[REF_INPUTS][0] if len(found[REF_INPUTS]) == 2 else -1
    if len(found[REF_INPUTS]) != 2 or found[REF_INPUTS][1] != 1 + config.obs_dim or rows <= 2 * config.window:
        raise WeightFileError(f"tensor {REF_INPUTS!r}: expected shape [T > {2 * config.window}, "
                              f"{1 + config.obs_dim}], found {list(found[REF_INPUTS])}")
    if found[REF_OUTPUTS] != (rows, OUTPUT_COLUMNS):
        raise WeightFileError(f"tensor {REF_OUTPUTS!r}: expected shape [{rows}, {OUTPUT_COLUMNS}], "
                              f"found {list(found[REF_OUTPUTS])}")
    offset = 0
    for name, shape, off in table:
        if off != offset:
            raise WeightFileError(f"tensor {name!r}: offset {off} is not contiguous (expected {offset})")
        offset += 4 * int(np.prod(shape, dtype=np.int64))
    return table


def decode_weight_file(data: bytes, verify_reference: bool = True, source: str = "<bytes>") -> WeightFile:
    """Checks in the order of docs/weight_format.md; `source` names the file in messages."""
    try:
        return _decode(data, verify_reference)
    except WeightFileError as err:
        raise WeightFileError(f"{source}: {err}") from None


def _decode(data: bytes, verify_reference: bool) -> WeightFile:
    if len(data) < PREAMBLE.size + SHA_BYTES:
        raise WeightFileError(f"file too short ({len(data)} bytes)")
    magic, version, header_len = PREAMBLE.unpack_from(data, 0)
    if magic != MAGIC:
        raise WeightFileError(f"bad magic {magic!r}, expected {MAGIC!r}")
    if version != FORMAT_VERSION:
        raise WeightFileError(f"format version {version}, this reader supports {FORMAT_VERSION}")
    if PREAMBLE.size + header_len + SHA_BYTES > len(data):
        raise WeightFileError(f"header length {header_len} runs past the end of the {len(data)}-byte file")
    raw = data[PREAMBLE.size:PREAMBLE.size + header_len]
    try:
        header = json.loads(raw.decode("utf-8"), parse_constant=_reject_constant,
                            object_pairs_hook=_unique_keys)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise WeightFileError(f"header is not UTF-8 JSON: {err}") from None
    config = _check_header(header)
    table = _check_tensor_table(header, config)
    data_start = PREAMBLE.size + header_len
    data_len = sum(4 * int(np.prod(shape, dtype=np.int64)) for _, shape, _ in table)
    want = data_start + data_len + SHA_BYTES
    if len(data) != want:
        raise WeightFileError(f"file size {len(data)} bytes, the header implies {want}")
    digest = hashlib.sha256(data[:-SHA_BYTES]).digest()
    if digest != data[-SHA_BYTES:]:
        raise WeightFileError(f"SHA-256 mismatch: stored {data[-SHA_BYTES:].hex()}, computed {digest.hex()}")
    tensors: Dict[str, np.ndarray] = {}
    for name, shape, off in table:
        count = int(np.prod(shape, dtype=np.int64))
        arr = np.frombuffer(data, dtype="<f4", count=count, offset=data_start + off).reshape(shape)
        tensors[name] = arr.astype(np.float32)
    for name, arr in tensors.items():
        if name == REF_OUTPUTS:
            bad = ~np.isfinite(arr)
            if not config.has_gate:
                bad[:, OUTPUT_COLUMNS - 1] = ~np.isnan(arr[:, OUTPUT_COLUMNS - 1])
            if bad.any():
                r, col = np.argwhere(bad)[0]
                raise WeightFileError(f"tensor {name!r}: value {arr[r, col]} at row {r}, column {col} "
                                      f"(NaN is allowed only in column {OUTPUT_COLUMNS - 1} without a gate)")
        elif not np.isfinite(arr).all():
            idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
            raise WeightFileError(f"tensor {name!r}: non-finite value {arr[idx]} at {list(idx)}")
    ref_in = tensors[REF_INPUTS]
    if ref_in[0, 0] != 1.0 or not np.isin(ref_in[:, 0], (0.0, 1.0)).all() or not (ref_in[1:, 0] == 1.0).any():
        raise WeightFileError(f"tensor {REF_INPUTS!r}: column 0 must be 0/1, start at row 0 and have "
                              f"another episode start inside")
    wf = WeightFile(header=header, tensors=tensors, sha256=data[-SHA_BYTES:].hex())
    if verify_reference:
        _check_reference(wf)
    return wf


def _check_reference(wf: WeightFile) -> None:
    got = replay_stream(wf.to_model(), wf.tensors[REF_INPUTS])
    want = wf.tensors[REF_OUTPUTS]
    tol = float(wf.header["reference"]["tolerance"])
    both_nan = np.isnan(got) & np.isnan(want)
    diff = np.where(both_nan, 0.0, np.abs(got.astype(np.float64) - want))
    diff = np.where(np.isnan(diff), np.inf, diff)
    if (diff > tol).any():
        r, col = np.argwhere(diff > tol)[0]
        raise WeightFileError(f"reference replay differs at row {r}, column {col}: stored {want[r, col]!r}, "
                              f"computed {got[r, col]!r} (tolerance {tol})")


def read_weight_file(path: str, verify_reference: bool = True) -> WeightFile:
    with open(path, "rb") as f:
        data = f.read()
    return decode_weight_file(data, verify_reference, source=path)


def load_policy(path: str, verify_reference: bool = True) -> Tuple[PolicyNet, WeightFile]:
    wf = read_weight_file(path, verify_reference)
    return wf.to_model(), wf

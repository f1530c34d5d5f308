"""The LCM wire protocol of docs/lcm_protocol.md: signed envelopes, rollout chunks, announces,
weight blob pieces, producer statuses.

Everything here is pure bytes <-> dataclasses (no sockets). The envelope's HMAC-SHA256 is
checked before the payload is decoded; a chunk's observations become one read-only numpy view
of the payload (`numpy.frombuffer`), no per-value copy.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import struct
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

from ppo_trainer.observation import OBS_DIM
from uavnav import policy_announce, policy_blob_piece, producer_status, rollout_chunk, signed_envelope

SCHEMA_VERSION = 1  # signed_envelope and policy_announce
CHUNK_SCHEMA_VERSION = 3  # rollout_chunk (v2: end_outcome, end_position; v3: end_layout, end_movers)
TAG_BYTES = 32
MAX_CHUNK_STEPS = 32
ACT_DIM = 4
N_TERMS = 5
DEFAULT_PREFIX = "UAVNAV_"
DEFAULT_URL = "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608"
MIN_KEY_BYTES = 16

# rollout_chunk.end_reason
END_NONE, END_GOAL, END_CRASH, END_OUT_OF_BOUNDS, END_TIME_LIMIT, END_PRODUCER = range(6)
_TERMINAL_REASONS = (END_GOAL, END_CRASH, END_OUT_OF_BOUNDS)
_TRUNCATING_REASONS = (END_TIME_LIMIT, END_PRODUCER)

# rollout_chunk.end_outcome: the simulator's detailed end (uav_sim::EpisodeOutcome, whose
# outcomeName() these mirror; test_evaluate.py checks them against the C++ worker).
OUTCOME_NAMES = ("none", "success", "crashed_floor", "crashed_tilt", "crashed_press",
                 "crashed_nonfinite", "out_back", "out_front", "out_roof", "out_side", "timeout")
OUTCOME_NONE, OUTCOME_SUCCESS, OUTCOME_TIMEOUT = 0, 1, 10
# The outcome name of an episode ended by its producer (no simulator outcome).
PRODUCER_OUTCOME = "producer"
# The end_reason each outcome code belongs to.
_REASON_OF_OUTCOME = ((END_NONE,) + (END_GOAL,) + (END_CRASH,) * 4 + (END_OUT_OF_BOUNDS,) * 4
                      + (END_TIME_LIMIT,))


def outcome_name(end_reason: int, end_outcome: int) -> str:
    """The episode's outcome as the CSV logs name it ("success", "crashed_floor", ...,
    "producer" for an episode its producer ended)."""
    return PRODUCER_OUTCOME if end_reason == END_PRODUCER else OUTCOME_NAMES[end_outcome]

_ENV_FINGERPRINT = signed_envelope._get_packed_fingerprint()
_CHUNK_FINGERPRINT = rollout_chunk._get_packed_fingerprint()
# rollout_chunk v2's fingerprint (lcm-gen's, from the .lcm before end_layout and end_movers): a
# producer built before v3 is told apart from a foreign message and refused by its schema.
_CHUNK_V2_FINGERPRINT = bytes.fromhex("2c3324d72372f9d6")
# schema, producer, run, episode, sequence, first_step, memory_start, policy_version, n, obs_dim, obs_length
_CHUNK_HEAD = struct.Struct(">hqqqqiiihhi")
# end_reason, end_outcome, end_position[3], end_layout, end_movers, lstm_dim
_CHUNK_END = struct.Struct(">bbfffibh")
_ENV_HEAD = struct.Struct(">hiqi")  # schema_version, key_id, session_id, payload_length
_SESSION = struct.Struct(">q")


class EnvelopeError(ValueError):
    """A message that is not a well-formed envelope (kind "decode") or fails its tag ("bad_tag")."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class PayloadError(ValueError):
    """A payload with a valid tag that does not decode into a valid message."""


def rollout_channel(prefix: str = DEFAULT_PREFIX) -> str:
    return prefix + "ROLLOUT"


def policy_channel(prefix: str = DEFAULT_PREFIX) -> str:
    return prefix + "POLICY"


def status_channel(prefix: str = DEFAULT_PREFIX) -> str:
    return prefix + "STATUS"


def blob_channel(prefix: str = DEFAULT_PREFIX) -> str:
    return prefix + "BLOB"


def fixed_rollout_channel(prefix: str = DEFAULT_PREFIX) -> str:
    """Where a fixed-weights rollout_worker sends its chunks: no trainer's rollout channel (those
    end in ROLLOUT) whatever the prefixes, so they can never be trained on."""
    return prefix + "ROLLOUT_FIXED"


# ----- keys -----
def read_key_file(path: str) -> bytes:
    """The shared key: hex digits in a text file (whitespace ignored), at least 16 bytes."""
    try:
        with open(path, "r", encoding="ascii") as f:
            text = "".join(f.read().split())
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"HMAC key file {path}: {e}") from e
    try:
        key = bytes.fromhex(text)
    except ValueError as e:
        raise ValueError(f"HMAC key file {path}: not hex digits ({e})") from e
    if len(key) < MIN_KEY_BYTES:
        raise ValueError(f"HMAC key file {path}: {len(key)} bytes, need at least {MIN_KEY_BYTES}")
    return key


def key_id_for(key: bytes) -> int:
    """Public fingerprint of a key (first 4 bytes of its SHA-256, signed big-endian): tells a
    receiver which key a sender used without revealing it."""
    return struct.unpack(">i", hashlib.sha256(key).digest()[:4])[0]


# ----- envelope -----
def envelope_tag(key: bytes, channel: str, session_id: int, payload: bytes) -> bytes:
    mac = hmac.new(key, digestmod=hashlib.sha256)
    mac.update(channel.encode("utf-8"))
    mac.update(_SESSION.pack(session_id))
    mac.update(payload)
    return mac.digest()


def seal(key: bytes, channel: str, session_id: int, payload: bytes) -> bytes:
    """The encoded signed_envelope carrying payload on channel."""
    env = signed_envelope()
    env.schema_version = SCHEMA_VERSION
    env.key_id = key_id_for(key)
    env.session_id = session_id
    env.payload_length = len(payload)
    env.payload = payload
    env.tag = envelope_tag(key, channel, session_id, payload)
    return env.encode()


def open_envelope(key: bytes, channel: str, data: bytes) -> Tuple[int, bytes]:
    """(session_id, payload) of a message received on channel; EnvelopeError otherwise. The tag
    is compared in constant time before anything of the payload is looked at."""
    if len(data) < 8 + _ENV_HEAD.size + TAG_BYTES:
        raise EnvelopeError("decode", f"{len(data)} bytes is shorter than an empty envelope")
    if data[:8] != _ENV_FINGERPRINT:
        raise EnvelopeError("decode", "not a signed_envelope (type fingerprint mismatch)")
    schema, key_id, session_id, length = _ENV_HEAD.unpack_from(data, 8)
    start = 8 + _ENV_HEAD.size
    if length < 0 or len(data) != start + length + TAG_BYTES:
        raise EnvelopeError("decode", f"payload_length {length} does not match the {len(data)}-byte message")
    if schema != SCHEMA_VERSION:
        raise EnvelopeError("decode", f"envelope schema {schema}, expected {SCHEMA_VERSION}")
    payload = data[start:start + length]
    tag = data[start + length:]
    if not hmac.compare_digest(tag, envelope_tag(key, channel, session_id, payload)):
        mine = key_id_for(key)
        hint = "" if key_id == mine else f" (signed with key id {key_id}, ours is {mine})"
        raise EnvelopeError("bad_tag", "HMAC tag mismatch" + hint)
    return session_id, payload


# ----- rollout chunk -----
@dataclass
class Chunk:
    producer_id: int
    run_id: int
    episode_id: int
    sequence: int
    first_step: int
    memory_start: int
    policy_version: int
    obs: np.ndarray  # (n, obs_dim) float32
    u: np.ndarray  # (n, 4) float32
    log_prob: np.ndarray  # (n,) float32
    value: np.ndarray  # (n,) float32
    reward: np.ndarray  # (n,) float32, raw
    reward_terms: np.ndarray  # (n, 5) float32, raw
    collided: np.ndarray  # (n,) bool
    terminated: np.ndarray  # (n,) bool
    truncated: np.ndarray  # (n,) bool
    end_reason: int = END_NONE
    end_outcome: int = OUTCOME_NONE  # OUTCOME_NAMES index when the chunk ends the episode
    end_position: Tuple[float, float, float] = (0.0, 0.0, 0.0)  # map (m), after the last step
    # When the chunk ends the episode: its uav_sim layout id and the moving obstacles in its world
    # (-1 each when the producer does not know); 0 otherwise.
    end_layout: int = 0
    end_movers: int = 0
    lstm_h: Optional[np.ndarray] = None  # (H,) before the first step, None without an LSTM
    lstm_c: Optional[np.ndarray] = None
    bootstrap_value: float = math.nan

    @property
    def n(self) -> int:
        return int(self.obs.shape[0])

    @property
    def end_step(self) -> int:
        """Episode step index just after the chunk's last step."""
        return self.first_step + self.n

    @property
    def ends_episode(self) -> bool:
        return self.end_reason != END_NONE

    @property
    def outcome(self) -> str:
        return outcome_name(self.end_reason, self.end_outcome)


def encode_chunk(c: Chunk) -> bytes:
    m = rollout_chunk()
    m.schema_version = CHUNK_SCHEMA_VERSION
    m.producer_id, m.run_id, m.episode_id, m.sequence = c.producer_id, c.run_id, c.episode_id, c.sequence
    m.first_step, m.memory_start, m.policy_version = c.first_step, c.memory_start, c.policy_version
    m.n = c.n
    m.obs_dim = int(c.obs.shape[1])
    m.obs = np.ascontiguousarray(c.obs, dtype="<f4").tobytes()
    m.obs_length = len(m.obs)
    m.u = np.asarray(c.u, dtype=np.float32).tolist()
    m.log_prob = np.asarray(c.log_prob, dtype=np.float32).tolist()
    m.value = np.asarray(c.value, dtype=np.float32).tolist()
    m.reward = np.asarray(c.reward, dtype=np.float32).tolist()
    m.reward_terms = np.asarray(c.reward_terms, dtype=np.float32).tolist()
    m.collided = [bool(x) for x in c.collided]
    m.terminated = [bool(x) for x in c.terminated]
    m.truncated = [bool(x) for x in c.truncated]
    m.end_reason = c.end_reason
    m.end_outcome = c.end_outcome
    m.end_position = [float(x) for x in c.end_position]
    m.end_layout, m.end_movers = c.end_layout, c.end_movers
    h = np.zeros(0, np.float32) if c.lstm_h is None else np.asarray(c.lstm_h, dtype=np.float32)
    cc = np.zeros(0, np.float32) if c.lstm_c is None else np.asarray(c.lstm_c, dtype=np.float32)
    m.lstm_dim = int(h.shape[0])
    m.lstm_h, m.lstm_c = h.tolist(), cc.tolist()
    m.bootstrap_value = float(c.bootstrap_value)
    return m.encode()


def decode_chunk(payload: bytes, obs_dim: int = OBS_DIM) -> Chunk:
    """A validated Chunk, or PayloadError naming what is wrong.

    Reads rollout_chunk's LCM encoding (big-endian, fields in .lcm order) with numpy views at
    computed offsets instead of the generated per-value decoder: ~5x less time in the receive
    thread. test_lcm.py checks it against the generated encoder, test_lcm_interop.py against
    the C++ one."""
    size = len(payload)
    if payload[:8] == _CHUNK_V2_FINGERPRINT:
        raise PayloadError(f"rollout_chunk schema 2, expected {CHUNK_SCHEMA_VERSION} "
                           "(its producer was built before end_layout and end_movers)")
    if size < 8 + _CHUNK_HEAD.size or payload[:8] != _CHUNK_FINGERPRINT:
        raise PayloadError("not a rollout_chunk (type fingerprint mismatch or too short)")
    (schema, producer_id, run_id, episode_id, sequence, first_step, memory_start, policy_version,
     n, odim, olen) = _CHUNK_HEAD.unpack_from(payload, 8)
    if schema != CHUNK_SCHEMA_VERSION:
        raise PayloadError(f"rollout_chunk schema {schema}, expected {CHUNK_SCHEMA_VERSION}")
    if not 1 <= n <= MAX_CHUNK_STEPS:
        raise PayloadError(f"n = {n}, expected 1..{MAX_CHUNK_STEPS}")
    if odim != obs_dim or olen != n * obs_dim * 4:
        raise PayloadError(f"obs: dim {odim} length {olen}, expected dim {obs_dim} length {n * obs_dim * 4}")
    if not 0 <= memory_start <= first_step:
        raise PayloadError(f"memory_start {memory_start} outside [0, first_step {first_step}]")
    if policy_version < 0:
        raise PayloadError(f"policy_version {policy_version} < 0")
    pos = 8 + _CHUNK_HEAD.size
    n_floats = n * (ACT_DIM + 3 + N_TERMS)  # u, log_prob, value, reward, reward_terms
    fixed_end = pos + olen + 4 * n_floats + 3 * n + _CHUNK_END.size
    if size < fixed_end:
        raise PayloadError(f"rollout_chunk truncated: {size} bytes, its steps need {fixed_end}")
    obs = np.frombuffer(payload, dtype="<f4", count=n * obs_dim, offset=pos).reshape(n, obs_dim)
    pos += olen
    floats = np.frombuffer(payload, dtype=">f4", count=n_floats, offset=pos).astype(np.float32)
    pos += 4 * n_floats
    flags = np.frombuffer(payload, dtype=np.int8, count=3 * n, offset=pos) != 0
    pos += 3 * n
    reason, end_outcome, ex, ey, ez, end_layout, end_movers, lstm_dim = _CHUNK_END.unpack_from(payload, pos)
    pos += _CHUNK_END.size
    if lstm_dim < 0:
        raise PayloadError(f"lstm_dim {lstm_dim} < 0")
    if size != pos + 8 * lstm_dim + 4:
        raise PayloadError(f"rollout_chunk is {size} bytes, its fields make {pos + 8 * lstm_dim + 4}")
    lstm_h = lstm_c = None
    if lstm_dim:
        lstm = np.frombuffer(payload, dtype=">f4", count=2 * lstm_dim, offset=pos).astype(np.float32)
        lstm_h, lstm_c = lstm[:lstm_dim], lstm[lstm_dim:]
    (bootstrap,) = struct.unpack_from(">f", payload, pos + 8 * lstm_dim)
    a = n * ACT_DIM
    u = floats[:a].reshape(n, ACT_DIM)
    log_prob, value, reward = floats[a:a + n], floats[a + n:a + 2 * n], floats[a + 2 * n:a + 3 * n]
    terms = floats[a + 3 * n:].reshape(n, N_TERMS)
    if not (np.isfinite(obs).all() and np.isfinite(floats).all()
            and (lstm_h is None or np.isfinite(lstm).all())):
        raise PayloadError("non-finite value in obs, u, log_prob, value, reward, terms or LSTM state")
    collided, terminated, truncated = flags[:n], flags[n:2 * n], flags[2 * n:]
    if terminated[:-1].any() or truncated[:-1].any():
        raise PayloadError("terminated/truncated before the chunk's last step")
    if terminated[-1] and truncated[-1]:
        raise PayloadError("last step both terminated and truncated")
    if reason in _TERMINAL_REASONS:
        ok = bool(terminated[-1])
    elif reason in _TRUNCATING_REASONS:
        ok = bool(truncated[-1]) and math.isfinite(bootstrap)
    else:
        ok = reason == END_NONE and not terminated[-1] and not truncated[-1]
    if not ok:
        raise PayloadError(f"end_reason {reason} disagrees with the last step's flags "
                           f"(terminated {bool(terminated[-1])}, truncated {bool(truncated[-1])}, "
                           f"bootstrap {bootstrap})")
    expected = END_NONE if reason == END_PRODUCER else reason
    if not (0 <= end_outcome < len(OUTCOME_NAMES) and _REASON_OF_OUTCOME[end_outcome] == expected):
        raise PayloadError(f"end_outcome {end_outcome} does not belong to end_reason {reason}")
    if not all(math.isfinite(x) for x in (ex, ey, ez)):
        raise PayloadError("non-finite end_position")
    if reason == END_NONE:
        layout_ok = end_layout == 0 and end_movers == 0
    else:
        layout_ok = end_layout >= -1 and end_movers >= -1
    if not layout_ok:
        raise PayloadError(f"end_layout {end_layout}, end_movers {end_movers} do not fit end_reason {reason} "
                           "(each >= -1 on the chunk that ends the episode, 0 on the others)")
    return Chunk(producer_id=producer_id, run_id=run_id, episode_id=episode_id, sequence=sequence,
                 first_step=first_step, memory_start=memory_start, policy_version=policy_version,
                 obs=obs, u=u, log_prob=log_prob, value=value, reward=reward, reward_terms=terms,
                 collided=collided, terminated=terminated, truncated=truncated, end_reason=reason,
                 end_outcome=end_outcome, end_position=(ex, ey, ez), end_layout=end_layout, end_movers=end_movers,
                 lstm_h=lstm_h, lstm_c=lstm_c, bootstrap_value=0.0 if terminated[-1] else float(bootstrap))


# ----- policy announce -----
@dataclass
class Announce:
    version: int
    sha256: bytes  # of the whole weight file
    path: str
    training_step: int = 0
    default_quota: int = 0
    quotas: Dict[int, int] = field(default_factory=dict)  # producer id -> steps for this version
    blob_size: int = 0
    blob_pieces: int = 0
    curriculum_stage: int = 0
    goal_radius_m: float = 0.0  # 0: the producers' own configured task
    mover_speed_mps: float = -1.0  # negative: the producers' own configured speed

    def quota_for(self, producer_id: int) -> int:
        return self.quotas.get(producer_id, self.default_quota)


def _decode_lcm(cls, payload: bytes):
    """payload decoded by the generated LCM class cls, its schema checked (PayloadError if not)."""
    name = cls.__name__
    try:
        m = cls.decode(payload)
    except Exception as e:
        raise PayloadError(f"{name} does not decode: {e}") from e
    if m.schema_version != SCHEMA_VERSION:
        raise PayloadError(f"{name} schema {m.schema_version}, expected {SCHEMA_VERSION}")
    return m


def encode_announce(a: Announce) -> bytes:
    if len(a.sha256) != 32:
        raise ValueError(f"sha256 must be 32 bytes, got {len(a.sha256)}")
    m = policy_announce()
    m.schema_version = SCHEMA_VERSION
    m.version = a.version
    m.sha256 = bytes(a.sha256)
    m.path = a.path
    m.training_step = a.training_step
    m.default_quota = a.default_quota
    ids = sorted(a.quotas)
    m.n_quotas = len(ids)
    m.producer_ids = ids
    m.step_quotas = [int(a.quotas[i]) for i in ids]
    m.blob_size = a.blob_size
    m.blob_pieces = a.blob_pieces
    m.curriculum_stage = a.curriculum_stage
    m.goal_radius_m = float(a.goal_radius_m)
    m.mover_speed_mps = float(a.mover_speed_mps)
    return m.encode()


def decode_announce(payload: bytes) -> Announce:
    m = _decode_lcm(policy_announce, payload)
    if m.n_quotas < 0 or len(m.producer_ids) != m.n_quotas or len(m.sha256) != 32:
        raise PayloadError("policy_announce: inconsistent lengths")
    return Announce(version=m.version, sha256=bytes(m.sha256), path=m.path,
                    training_step=m.training_step, default_quota=m.default_quota,
                    quotas=dict(zip(m.producer_ids, m.step_quotas)),
                    blob_size=m.blob_size, blob_pieces=m.blob_pieces,
                    curriculum_stage=m.curriculum_stage, goal_radius_m=m.goal_radius_m,
                    mover_speed_mps=m.mover_speed_mps)


# ----- producer status (liveness) -----
@dataclass
class Status:
    """A producer that used its quota of policy_version says so (docs/lcm_protocol.md,
    "Liveness"): it has produced and sent `steps` steps with that version, the last chunk of
    its run numbered last_sequence (-1: none yet)."""
    producer_id: int
    run_id: int
    policy_version: int
    quota: int
    steps: int
    last_sequence: int


def encode_status(st: Status) -> bytes:
    m = producer_status()
    m.schema_version = SCHEMA_VERSION
    m.producer_id, m.run_id, m.policy_version = st.producer_id, st.run_id, st.policy_version
    m.quota, m.steps, m.last_sequence = st.quota, st.steps, st.last_sequence
    return m.encode()


def decode_status(payload: bytes) -> Status:
    m = _decode_lcm(producer_status, payload)
    if m.policy_version < 0 or m.steps < 0 or m.last_sequence < -1:
        raise PayloadError(f"producer_status: version {m.policy_version}, steps {m.steps}, "
                           f"last_sequence {m.last_sequence} out of range")
    return Status(producer_id=m.producer_id, run_id=m.run_id, policy_version=m.policy_version,
                  quota=m.quota, steps=m.steps, last_sequence=m.last_sequence)


# ----- weight blob pieces (producers that cannot read the announced path) -----
BLOB_PIECE_BYTES = 48 * 1024  # policy_blob_piece.lcm: at most 48 KB, one datagram with the envelope


@dataclass
class BlobPiece:
    version: int
    index: int
    count: int
    data: bytes


def split_blob(version: int, data: bytes) -> List[BlobPiece]:
    """A weight file's bytes as the pieces of its announce (blob_pieces = len of the result)."""
    count = max(1, math.ceil(len(data) / BLOB_PIECE_BYTES))
    if count > 32767:
        raise ValueError(f"a {len(data)}-byte file needs {count} pieces, more than an int16 counts")
    return [BlobPiece(version, i, count, data[i * BLOB_PIECE_BYTES:(i + 1) * BLOB_PIECE_BYTES])
            for i in range(count)]


def encode_blob_piece(p: BlobPiece) -> bytes:
    if not 0 < len(p.data) <= BLOB_PIECE_BYTES or not 0 <= p.index < p.count:
        raise ValueError(f"blob piece {p.index} of {p.count} with {len(p.data)} bytes")
    m = policy_blob_piece()
    m.schema_version = SCHEMA_VERSION
    m.version, m.index, m.count = p.version, p.index, p.count
    m.length = len(p.data)
    m.data = bytes(p.data)
    return m.encode()


def decode_blob_piece(payload: bytes) -> BlobPiece:
    m = _decode_lcm(policy_blob_piece, payload)
    if not 0 <= m.index < m.count or not 0 < m.length <= BLOB_PIECE_BYTES \
            or len(m.data) != m.length:  # the lcm module reads a truncated array short, silently
        raise PayloadError(f"policy_blob_piece: schema {m.schema_version}, piece {m.index} of {m.count}, "
                           f"{m.length} bytes")
    return BlobPiece(version=m.version, index=m.index, count=m.count, data=bytes(m.data))

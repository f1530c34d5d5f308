"""The wire codec: envelope tag layout, chunk and announce round trips, payload validation."""

import hashlib
import hmac
import math
import struct

import numpy as np
import pytest

from chunk_factory import make_chunk
from ppo_trainer import lcm_codec as codec

KEY = bytes(range(32))


def test_tag_is_hmac_sha256_of_channel_session_big_endian_and_payload():
    payload = b"\x01\x02payload"
    expected = hmac.new(KEY, b"P_ROLLOUT" + struct.pack(">q", 0x0102030405060708) + payload, hashlib.sha256).digest()
    assert codec.envelope_tag(KEY, "P_ROLLOUT", 0x0102030405060708, payload) == expected
    data = codec.seal(KEY, "P_ROLLOUT", 0x0102030405060708, payload)
    assert data.endswith(expected)


def test_open_envelope_returns_session_and_payload_and_refuses_other_channel_or_key():
    data = codec.seal(KEY, "A", -5, b"xyz")
    assert codec.open_envelope(KEY, "A", data) == (-5, b"xyz")
    with pytest.raises(codec.EnvelopeError) as e:
        codec.open_envelope(KEY, "B", data)
    assert e.value.kind == "bad_tag"
    with pytest.raises(codec.EnvelopeError) as e:
        codec.open_envelope(bytes(32), "A", data)
    assert e.value.kind == "bad_tag" and "key id" in str(e.value)


@pytest.mark.parametrize("mutate", [lambda d: d[:-1], lambda d: d + b"\0", lambda d: b"\0" * 8 + d[8:],
                                    lambda d: b"garbage"])
def test_open_envelope_reports_decode_error_for_truncated_extended_or_foreign_bytes(mutate):
    data = codec.seal(KEY, "A", 1, b"0123456789")
    with pytest.raises(codec.EnvelopeError) as e:
        codec.open_envelope(KEY, "A", mutate(data))
    assert e.value.kind == "decode"


def test_chunk_round_trip_keeps_every_field_and_fits_one_datagram():
    c = make_chunk(first_step=64, n=32, producer_id=3, run_id=44, episode_id=9, sequence=17, version=5,
                   end_reason=codec.END_TIME_LIMIT, bootstrap=2.5, memory_start=10,
                   end_position=(12.5, -0.75, 2.25), end_layout=7, end_movers=6)
    payload = codec.encode_chunk(c)
    assert len(codec.seal(KEY, "P_ROLLOUT", 1, payload)) < 60_000
    d = codec.decode_chunk(payload)
    for name in ("producer_id", "run_id", "episode_id", "sequence", "first_step", "memory_start",
                 "policy_version", "end_reason", "end_outcome", "end_position", "end_layout", "end_movers"):
        assert getattr(d, name) == getattr(c, name), name
    for name in ("obs", "u", "log_prob", "value", "reward", "reward_terms", "collided", "terminated",
                 "truncated", "lstm_h", "lstm_c"):
        np.testing.assert_array_equal(getattr(d, name), getattr(c, name), err_msg=name)
    assert d.bootstrap_value == 2.5
    assert d.outcome == "timeout"
    assert d.obs.dtype == np.float32 and d.obs.shape == (32, 371)
    assert not d.obs.flags.owndata  # a view of the payload: one numpy call, no copy per value


@pytest.mark.parametrize("end_reason, end_outcome, name", [
    (codec.END_GOAL, 1, "success"), (codec.END_CRASH, 2, "crashed_floor"), (codec.END_CRASH, 3, "crashed_tilt"),
    (codec.END_CRASH, 4, "crashed_press"), (codec.END_CRASH, 5, "crashed_nonfinite"),
    (codec.END_OUT_OF_BOUNDS, 6, "out_back"), (codec.END_OUT_OF_BOUNDS, 7, "out_front"),
    (codec.END_OUT_OF_BOUNDS, 8, "out_roof"), (codec.END_OUT_OF_BOUNDS, 9, "out_side"),
    (codec.END_TIME_LIMIT, 10, "timeout"), (codec.END_PRODUCER, 0, "producer")])
def test_every_end_outcome_decodes_under_its_end_reason(end_reason, end_outcome, name):
    c = make_chunk(n=3, end_reason=end_reason, end_outcome=end_outcome, end_position=(1.0, 2.0, 3.0))
    d = codec.decode_chunk(codec.encode_chunk(c))
    assert (d.end_reason, d.end_outcome, d.outcome, d.end_position) == (end_reason, end_outcome, name, (1, 2, 3))


def test_chunk_without_lstm_and_nan_bootstrap_decodes():
    d = codec.decode_chunk(codec.encode_chunk(make_chunk(n=5, lstm_dim=0)))
    assert d.lstm_h is None and d.lstm_c is None and math.isnan(d.bootstrap_value) and d.n == 5


@pytest.mark.parametrize("break_it, message", [
    (lambda c: setattr(c, "end_reason", codec.END_GOAL), "end_reason"),
    (lambda c: c.terminated.__setitem__(3, True), "before the chunk's last step"),
    (lambda c: c.obs.__setitem__((0, 0), np.nan), "non-finite"),
    (lambda c: setattr(c, "memory_start", 40), "memory_start"),
    (lambda c: setattr(c, "end_outcome", codec.OUTCOME_TIMEOUT), "end_outcome"),
    (lambda c: setattr(c, "end_layout", 3), "end_layout 3"),  # a chunk that does not end its episode
    (lambda c: setattr(c, "end_movers", -1), "end_movers -1"),
])
def test_decode_chunk_rejects_inconsistent_payloads(break_it, message):
    c = make_chunk(first_step=32, n=8)
    break_it(c)
    with pytest.raises(codec.PayloadError, match=message):
        codec.decode_chunk(codec.encode_chunk(c))


@pytest.mark.parametrize("end_reason, end_outcome, position", [
    (codec.END_CRASH, 6, (0.0, 0.0, 0.0)),  # an out-of-bounds outcome under "crashed"
    (codec.END_GOAL, 10, (0.0, 0.0, 0.0)),
    (codec.END_PRODUCER, 10, (0.0, 0.0, 0.0)),  # a producer end has no simulator outcome
    (codec.END_TIME_LIMIT, 11, (0.0, 0.0, 0.0)),  # beyond the table
    (codec.END_GOAL, 1, (math.nan, 0.0, 0.0)),
])
def test_decode_chunk_rejects_an_end_outcome_or_position_that_does_not_fit(end_reason, end_outcome, position):
    c = make_chunk(n=4, end_reason=end_reason, end_outcome=end_outcome, end_position=position)
    with pytest.raises(codec.PayloadError, match="end_outcome|end_position"):
        codec.decode_chunk(codec.encode_chunk(c))


@pytest.mark.parametrize("layout, movers", [(-1, -1), (0, 0), (7, 6), (104, 20), (2_000_000, 127)])
def test_the_ending_chunks_layout_and_movers_decode_from_minus_one_up(layout, movers):
    c = make_chunk(n=3, end_reason=codec.END_CRASH, end_layout=layout, end_movers=movers)
    d = codec.decode_chunk(codec.encode_chunk(c))
    assert (d.end_layout, d.end_movers) == (layout, movers)


@pytest.mark.parametrize("layout, movers", [(-2, 0), (0, -2), (-5, -128)])
def test_decode_chunk_rejects_an_end_layout_or_movers_below_minus_one(layout, movers):
    c = make_chunk(n=3, end_reason=codec.END_GOAL, end_layout=layout, end_movers=movers)
    with pytest.raises(codec.PayloadError, match=f"end_layout {layout}, end_movers {movers}"):
        codec.decode_chunk(codec.encode_chunk(c))


def test_decode_chunk_refuses_another_schema_number():
    payload = bytearray(codec.encode_chunk(make_chunk(n=2)))
    payload[8:10] = (2).to_bytes(2, "big")
    with pytest.raises(codec.PayloadError, match="schema 2, expected 3"):
        codec.decode_chunk(bytes(payload))


def test_decode_chunk_names_both_schemas_for_a_chunk_of_a_producer_built_before_v3():
    n, obs_dim = 2, 371
    v3 = codec.encode_chunk(make_chunk(n=n, obs_dim=obs_dim, end_reason=codec.END_GOAL))
    # v2 is v3 without end_layout (int32) and end_movers (int8) after end_position, under its
    # own type fingerprint and schema 2.
    layout_at = 8 + struct.calcsize(">hqqqqiiihhi") + n * obs_dim * 4 + 4 * n * 12 + 3 * n + 2 + 12
    v2 = bytes.fromhex("2c3324d72372f9d6") + (2).to_bytes(2, "big") + v3[10:layout_at] + v3[layout_at + 5:]
    with pytest.raises(codec.PayloadError, match=r"rollout_chunk schema 2, expected 3 \(its producer was built"):
        codec.decode_chunk(v2)


def test_decode_chunk_rejects_wrong_obs_dim_truncation_and_trailing_bytes():
    payload = codec.encode_chunk(make_chunk(n=4))
    with pytest.raises(codec.PayloadError, match="obs"):
        codec.decode_chunk(payload, obs_dim=368)
    with pytest.raises(codec.PayloadError):
        codec.decode_chunk(payload[:-10])
    with pytest.raises(codec.PayloadError, match="its fields make"):
        codec.decode_chunk(payload + b"\0\0")


def test_announce_round_trip_and_quota_for_listed_and_unlisted_producers():
    a = codec.Announce(version=7, sha256=hashlib.sha256(b"w").digest(), path="/tmp/p.uavw", training_step=99,
                       default_quota=100, quotas={5: 600, 2: 300}, blob_size=1234, blob_pieces=0,
                       curriculum_stage=2, goal_radius_m=0.6, mover_speed_mps=0.5)
    d = codec.decode_announce(codec.encode_announce(a))
    assert d == a
    assert d.quota_for(5) == 600 and d.quota_for(42) == 100


def test_blob_pieces_split_a_file_into_48_kb_datagrams_and_round_trip():
    data = bytes(range(256)) * 500  # 128,000 bytes -> 3 pieces
    pieces = codec.split_blob(7, data)
    assert [(p.version, p.index, p.count, len(p.data)) for p in pieces] == \
        [(7, 0, 3, 49152), (7, 1, 3, 49152), (7, 2, 3, 128000 - 2 * 49152)]
    sealed = [codec.seal(KEY, codec.blob_channel("P_"), 9, codec.encode_blob_piece(p)) for p in pieces]
    assert max(len(m) for m in sealed) < 60000  # one datagram each (docs/lcm_protocol.md)
    back = [codec.decode_blob_piece(codec.open_envelope(KEY, "P_BLOB", m)[1]) for m in sealed]
    assert b"".join(p.data for p in back) == data and back == pieces
    with pytest.raises(ValueError):
        codec.encode_blob_piece(codec.BlobPiece(1, 3, 3, b"x"))  # index out of range
    bad = codec.encode_blob_piece(pieces[0])
    with pytest.raises(codec.PayloadError):
        codec.decode_blob_piece(bad[:-10])


def test_no_prefix_makes_a_fixed_weights_channel_a_trainers_rollout_channel():
    for prefix in ("UAVNAV_", "X_", "X_ROLLOUT_", ""):
        assert not codec.fixed_rollout_channel(prefix).endswith("ROLLOUT")


def test_status_round_trip_and_out_of_range_fields_are_refused():
    st = codec.Status(producer_id=3, run_id=2**40, policy_version=12, quota=1056, steps=1060, last_sequence=-1)
    assert codec.decode_status(codec.encode_status(st)) == st
    assert codec.status_channel("P_") == "P_STATUS"
    with pytest.raises(codec.PayloadError, match="out of range"):
        codec.decode_status(codec.encode_status(codec.Status(3, 1, 12, 1056, -5, 0)))
    with pytest.raises(codec.PayloadError, match="does not decode"):
        codec.decode_status(codec.encode_announce(codec.Announce(version=1, sha256=bytes(32), path="p")))


def test_read_key_file_parses_hex_and_rejects_short_keys(tmp_path):
    good = tmp_path / "k"
    good.write_text("00112233445566778899aabbccddeeff\n0011\n")
    assert codec.read_key_file(str(good)) == bytes.fromhex("00112233445566778899aabbccddeeff0011")
    short = tmp_path / "s"
    short.write_text("0011")
    with pytest.raises(ValueError, match="at least"):
        codec.read_key_file(str(short))
    with pytest.raises(ValueError):
        codec.read_key_file(str(tmp_path / "missing"))


def test_key_id_is_first_four_sha256_bytes_signed():
    assert codec.key_id_for(KEY) == struct.unpack(">i", hashlib.sha256(KEY).digest()[:4])[0]

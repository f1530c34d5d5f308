"""master_port: a port for a master of one's own, outside the kernel's ephemeral range."""
from __future__ import annotations

import socket
from pathlib import Path

import pytest

from ppo_trainer import master_port as mp


def test_ephemeral_range_is_read_and_defaults_when_unreadable(tmp_path: Path) -> None:
    f = tmp_path / "range"
    f.write_text("40000\t50000\n")
    assert mp.ephemeral_range(str(f)) == (40000, 50000)
    assert mp.ephemeral_range(str(tmp_path / "missing")) == (32768, 60999)
    f.write_text("garbage\n")
    assert mp.ephemeral_range(str(f)) == (32768, 60999)


def test_candidates_take_the_larger_span_outside_the_range() -> None:
    assert mp.candidate_range(32768, 60999) == range(mp.LOWEST_PORT, 32768)
    assert mp.candidate_range(21000, 40000) == range(40001, 65536)
    assert len(mp.candidate_range(1024, 65535)) == 0


def test_ports_are_outside_the_ephemeral_range_distinct_and_bindable() -> None:
    low, high = mp.ephemeral_range()
    ports = [mp.master_port() for _ in range(20)]
    assert len(set(ports)) == len(ports)
    for port in ports:
        assert not low <= port <= high and port >= mp.LOWEST_PORT
        with socket.socket() as s:
            s.bind(("", port))


def test_a_port_in_use_is_not_chosen(monkeypatch: pytest.MonkeyPatch) -> None:
    with socket.socket() as held:
        held.bind(("", 0))
        taken = held.getsockname()[1]
        monkeypatch.setattr(mp, "candidate_range", lambda low, high: range(taken, taken + 1))
        with pytest.raises(RuntimeError, match="no free port found"):
            mp.master_port()


def test_no_candidate_is_an_error(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mp, "candidate_range", lambda low, high: range(0))
    with pytest.raises(RuntimeError, match="no port outside the ephemeral range"):
        mp.master_port()

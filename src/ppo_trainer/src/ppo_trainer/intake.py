"""LCM rollout intake: a receive thread that verifies, decodes and enqueues chunks, and counts.

The thread never trains and never raises: every message ends up either in the queue or in a
counter (docs/lcm_protocol.md, "Counters"). Counters are per producer where the producer is
known (a chunk whose tag verified and whose payload decoded); messages that fail before that
are counted as unattributed. The trainer drains the queue between updates and gets each chunk
with its freshness (policy lag <= max_lag) judged against the version current at drain time.
Producer statuses ("I used my quota", docs/lcm_protocol.md "Liveness") arrive on their own
channel through the same socket, so a status is handled after every chunk its producer sent
before it; the newest per producer waits for `take_statuses()`.
"""

from __future__ import annotations

import collections
import re
import threading
import time
from dataclasses import asdict, dataclass, field
from typing import Deque, Dict, List, Optional, Tuple

import lcm

from ppo_trainer.lcm_codec import (Chunk, EnvelopeError, PayloadError, Status, decode_chunk, decode_status,
                                   open_envelope)
from ppo_trainer.observation import OBS_DIM

StreamKey = Tuple[int, int]  # (producer_id, run_id)


@dataclass
class ProducerCounters:
    received: int = 0  # chunks accepted into the queue
    steps: int = 0  # steps in those chunks
    lost: int = 0  # chunks missing from the sequence (gaps)
    duplicates: int = 0  # repeated or out-of-order sequence numbers, dropped
    stale: int = 0  # policy lag > max_lag at drain time (kept as context only)
    restarts: int = 0  # new run ids after the first
    statuses: int = 0  # producer_status messages accepted ("quota used, waiting")


@dataclass
class UnattributedCounters:
    decode_failures: int = 0  # not an envelope, wrong fingerprint, truncated; or a bad payload
    bad_tag: int = 0  # HMAC mismatch (forged, corrupted or signed with another key)
    wrong_session: int = 0  # valid tag but another trainer session (an old or foreign stream)
    overflow: int = 0  # queue full, dropped
    last_error: str = ""


@dataclass
class IntakeCounters:
    producers: Dict[int, ProducerCounters] = field(default_factory=dict)
    unattributed: UnattributedCounters = field(default_factory=UnattributedCounters)

    def total(self, name: str) -> int:
        return sum(getattr(p, name) for p in self.producers.values())

    def to_dict(self) -> Dict[str, object]:
        return {"producers": {k: asdict(v) for k, v in self.producers.items()},
                "unattributed": asdict(self.unattributed)}


class ChunkIntake:
    """Verification, decoding and sequence bookkeeping of rollout chunks, without a socket.

    `handle(channel, data)` is what the LCM callback calls; tests may call it directly.
    Messages on `status_channel` (if given) are producer statuses, all others chunks.
    """

    def __init__(self, key: bytes, channel: str, session_id: int, obs_dim: int = OBS_DIM,
                 max_queue: int = 8192, status_channel: Optional[str] = None) -> None:
        self.key = key
        self.channel = channel
        self.status_channel = status_channel
        self._statuses: Dict[int, Status] = {}
        self.session_id = session_id
        self.obs_dim = obs_dim
        self.max_queue = max_queue
        self._queue: Deque[Chunk] = collections.deque()
        self._last_seq: Dict[StreamKey, int] = {}
        self._run_of: Dict[int, int] = {}
        self._counters = IntakeCounters()
        self._lock = threading.Lock()

    def _producer(self, pid: int) -> ProducerCounters:
        c = self._counters.producers.get(pid)
        if c is None:
            c = self._counters.producers[pid] = ProducerCounters()
        return c

    def handle(self, channel: str, data: bytes) -> None:
        try:
            self._handle(channel, data)
        except Exception as e:  # never let input kill the receive thread
            with self._lock:
                self._counters.unattributed.decode_failures += 1
                self._counters.unattributed.last_error = f"unexpected: {e!r}"

    def _open(self, channel: str, data: bytes) -> Optional[bytes]:
        """The payload of a message of our session with a valid tag, else None (counted)."""
        un = self._counters.unattributed
        try:
            session, payload = open_envelope(self.key, channel, data)
        except EnvelopeError as e:
            with self._lock:
                if e.kind == "bad_tag":
                    un.bad_tag += 1
                else:
                    un.decode_failures += 1
                un.last_error = str(e)
            return None
        if session != self.session_id:
            with self._lock:
                un.wrong_session += 1
                un.last_error = f"session {session}, ours is {self.session_id}"
            return None
        return payload

    def _handle(self, channel: str, data: bytes) -> None:
        payload = self._open(channel, data)
        if payload is None:
            return
        un = self._counters.unattributed
        if channel == self.status_channel:
            try:
                status = decode_status(payload)
            except PayloadError as e:
                with self._lock:
                    un.decode_failures += 1
                    un.last_error = str(e)
                return
            with self._lock:
                self._producer(status.producer_id).statuses += 1
                self._statuses[status.producer_id] = status
            return
        try:
            chunk = decode_chunk(payload, self.obs_dim)
        except PayloadError as e:
            with self._lock:
                un.decode_failures += 1
                un.last_error = str(e)
            return
        stream = (chunk.producer_id, chunk.run_id)
        with self._lock:
            pc = self._producer(chunk.producer_id)
            last = self._last_seq.get(stream)
            if last is not None and chunk.sequence <= last:
                pc.duplicates += 1
                return
            if last is None:
                previous_run = self._run_of.get(chunk.producer_id)
                if previous_run is not None and previous_run != chunk.run_id:
                    pc.restarts += 1
                self._run_of[chunk.producer_id] = chunk.run_id
            elif chunk.sequence > last + 1:
                pc.lost += chunk.sequence - last - 1
            self._last_seq[stream] = chunk.sequence
            if len(self._queue) >= self.max_queue:
                un.overflow += 1
                return
            pc.received += 1
            pc.steps += chunk.n
            self._queue.append(chunk)

    def drain(self, current_version: int, max_lag: int = 0) -> List[Tuple[Chunk, bool]]:
        """Every queued chunk in arrival order with `fresh` = its version is within max_lag of
        current_version (and not newer). Stale chunks are counted here."""
        with self._lock:
            chunks = list(self._queue)
            self._queue.clear()
            out = []
            for c in chunks:
                fresh = current_version - max_lag <= c.policy_version <= current_version
                if not fresh:
                    self._producer(c.producer_id).stale += 1
                out.append((c, fresh))
        return out

    def take_statuses(self) -> List[Status]:
        """The newest status of each producer since the last call. Take them before draining:
        every chunk a status speaks of is then in the queue already."""
        with self._lock:
            out = list(self._statuses.values())
            self._statuses.clear()
        return out

    def queued(self) -> int:
        with self._lock:
            return len(self._queue)

    def counters(self) -> IntakeCounters:
        """A consistent copy."""
        with self._lock:
            return IntakeCounters(
                producers={k: ProducerCounters(**asdict(v)) for k, v in self._counters.producers.items()},
                unattributed=UnattributedCounters(**asdict(self._counters.unattributed)))


class LcmIntake(ChunkIntake):
    """ChunkIntake fed by its own LCM handle and receive thread on `channel` (and
    `status_channel`)."""

    def __init__(self, url: str, key: bytes, channel: str, session_id: int, obs_dim: int = OBS_DIM,
                 max_queue: int = 8192, status_channel: Optional[str] = None) -> None:
        super().__init__(key, channel, session_id, obs_dim, max_queue, status_channel)
        self.url = url
        self._lc = lcm.LCM(url)
        # LCM subscribes by regular expression: the channel name must match literally.
        self._subs = [self._lc.subscribe(re.escape(c), self.handle)
                      for c in (channel, status_channel) if c is not None]
        # LCM's own receive thread queues at most 30 messages per subscription by default and
        # drops the rest silently (no kernel counter sees it): a burst of chunks after an
        # announce is larger than that while this thread is busy. Allow max_queue.
        for sub in self._subs:
            sub.set_queue_capacity(max_queue)
        self._stop = threading.Event()
        self._thread: Optional[threading.Thread] = None
        self.handled = 0

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="lcm-intake", daemon=True)
            self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                if self._lc.handle_timeout(50) > 0:
                    self.handled += 1
            except Exception as e:  # a socket error: keep the thread alive, count it
                with self._lock:
                    self._counters.unattributed.last_error = f"lcm: {e!r}"
                time.sleep(0.05)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
            self._thread = None
        for sub in self._subs:
            try:
                self._lc.unsubscribe(sub)
            except Exception:
                pass
        self._subs = []

    def __enter__(self) -> "LcmIntake":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

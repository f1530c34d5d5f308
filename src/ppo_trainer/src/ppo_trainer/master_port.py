"""A TCP port for a ROS master of one's own (`roslaunch -p PORT`).

Binding port 0 and closing the socket gives a port from the kernel's ephemeral range, and every
ROS node's XML-RPC and TCPROS servers bind port 0 too: one of them may take the port before
roslaunch binds it ("port ... is already in use"; seen in CI with several launches starting at
once). A port outside the ephemeral range is never handed out that way, so only another explicit
choice can take it; the ports this process has already chosen are not chosen again.
"""
from __future__ import annotations

import random
import socket
from typing import Set, Tuple

EPHEMERAL_RANGE_FILE = "/proc/sys/net/ipv4/ip_local_port_range"
LOWEST_PORT = 20000  # below: registered services (11311 is the default master)
TRIES = 200

_chosen: Set[int] = set()
_random = random.SystemRandom()  # not the global generator, which a caller may have seeded


def ephemeral_range(path: str = EPHEMERAL_RANGE_FILE) -> Tuple[int, int]:
    """The kernel's ephemeral port range (Linux's default 32768-60999 when it cannot be read)."""
    try:
        with open(path) as f:
            low, high = (int(v) for v in f.read().split())
        return low, high
    except (OSError, ValueError):
        return 32768, 60999


def candidate_range(low: int, high: int) -> range:
    """The larger span outside [low, high] and above LOWEST_PORT."""
    below = range(LOWEST_PORT, max(LOWEST_PORT, low))
    above = range(min(high + 1, 65536), 65536)
    return below if len(below) >= len(above) else above


def bindable(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("", port))  # all interfaces, as the master binds it
        except OSError:
            return False
    return True


def master_port() -> int:
    """A free port outside the ephemeral range, not chosen before by this process."""
    candidates = candidate_range(*ephemeral_range())
    if len(candidates) == 0:
        raise RuntimeError(f"no port outside the ephemeral range ({EPHEMERAL_RANGE_FILE}) above {LOWEST_PORT}")
    for _ in range(TRIES):
        port = _random.choice(candidates)
        if port not in _chosen and bindable(port):
            _chosen.add(port)
            return port
    raise RuntimeError(f"no free port found in {TRIES} tries in {candidates.start}-{candidates.stop - 1}")

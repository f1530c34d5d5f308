"""Helpers shared by the uav_sim rostest check nodes: collecting messages and waiting on wall time
(the lockstep test runs on sim time, which only moves when the test answers)."""
import threading
import time
from typing import Callable, Generic, List, Optional, TypeVar

import rospy

T = TypeVar("T")


class Collector(Generic[T]):
    """Subscribes a topic and keeps every message received, in order."""

    def __init__(self, topic: str, msg_type: type, tcp_nodelay: bool = True) -> None:
        self._lock = threading.Lock()
        self._msgs: List[T] = []
        self.sub = rospy.Subscriber(topic, msg_type, self._on_msg, queue_size=1000, tcp_nodelay=tcp_nodelay)

    def _on_msg(self, msg: T) -> None:
        with self._lock:
            self._msgs.append(msg)

    def count(self) -> int:
        with self._lock:
            return len(self._msgs)

    def all(self) -> List[T]:
        with self._lock:
            return list(self._msgs)

    def latest(self) -> Optional[T]:
        with self._lock:
            return self._msgs[-1] if self._msgs else None

    def wait_for(self, pred: Callable[[T], bool], timeout_s: float, start: int = 0) -> Optional[T]:
        """First message from index start on that satisfies pred, waiting up to timeout_s wall."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self._lock:
                for msg in self._msgs[start:]:
                    if pred(msg):
                        return msg
            time.sleep(0.005)
        return None

    def wait_count(self, n: int, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if self.count() >= n:
                return True
            time.sleep(0.005)
        return False


def wait_connected(pub: rospy.Publisher, timeout_s: float = 20.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not rospy.is_shutdown():
        if pub.get_num_connections() > 0:
            return True
        time.sleep(0.01)
    return False

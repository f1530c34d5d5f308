#!/usr/bin/env python3
"""rostest check (train_loop.test): launch/train.launch trains for a few updates through ROS.

The lockstep simulator, policy_node (explore, ~stream) and ppo_trainer_node run as launched;
this node only listens. It waits until the running policy_node reports (on /diagnostics) that it
flies the trainer's UPDATES-th version, then checks what each update said on /ppo_trainer/stats
and what the policy node counted: the trainer's log-probabilities of the streamed actions equal
the node's within 1e-4 every update, every chunk arrived and verified (nothing lost, forged,
duplicated or from another session), each batch holds at most the announced quota
(steps_per_update + 32) of one version, the node withheld its answer at every quota and resumed
on the next version, and no streamed episode broke."""
import os
import shutil
import threading
import time
import unittest
from typing import Dict, List, Optional

import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Log
from uav_nav_msgs.msg import TrainerStats

NS = "/uav0"
UPDATES = 4          # versions the node must fly after version 0
QUOTA_MARGIN = 32    # trainer.yaml quota_margin
LOGPROB_TOL = 1e-4   # DESIGN 4.5
STALE_RUN_S = 3600.0


def remove_stale_runs(out_dir: str) -> None:
    """Earlier runs of this test left their output beside ours (a rostest cannot clean up after
    its launch ends); runs older than an hour are removed."""
    parent = os.path.dirname(os.path.abspath(out_dir))
    for name in os.listdir(parent) if os.path.isdir(parent) else []:
        path = os.path.join(parent, name)
        if path != os.path.abspath(out_dir) and time.time() - os.path.getmtime(path) > STALE_RUN_S:
            shutil.rmtree(path, ignore_errors=True)


class TrainLoopTest(unittest.TestCase):
    def setUp(self) -> None:
        self.lock = threading.Lock()
        self.stats: List[TrainerStats] = []
        self.diag: Optional[Dict[str, str]] = None
        self.versions_seen: List[int] = []
        self.node_warnings: List[str] = []
        rospy.Subscriber("/ppo_trainer/stats", TrainerStats, self.on_stats, queue_size=100)
        rospy.Subscriber("/rosout_agg", Log, self.on_log, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diag, queue_size=10)

    def on_stats(self, msg: TrainerStats) -> None:
        with self.lock:
            self.stats.append(msg)

    def on_log(self, msg: Log) -> None:
        # The launch logs to files that a failed CI run loses; a failed counter check quotes these.
        if msg.level >= Log.WARN and "policy" in msg.name:
            with self.lock:
                self.node_warnings.append(f"{msg.header.stamp.to_sec():.3f} {msg.name}: {msg.msg}")

    def on_diag(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == NS + "/policy: policy":
                values = {kv.key: kv.value for kv in status.values}
                with self.lock:
                    self.diag = values
                    v = int(values["policy_version"])
                    if not self.versions_seen or self.versions_seen[-1] != v:
                        self.versions_seen.append(v)

    def diag_value(self, key: str) -> int:
        with self.lock:
            return int(float(self.diag[key]))

    def wait(self, pred, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s  # wall time: sim time only moves with the loop
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                if pred():
                    return True
            time.sleep(0.1)
        return False

    def test_policy_version_advances_on_the_running_node_with_exact_log_probs(self) -> None:
        out_dir = rospy.get_param("/ppo_trainer/out_dir")
        steps_per_update = int(rospy.get_param("/ppo_trainer/steps_per_update"))
        remove_stale_runs(out_dir)
        quota = steps_per_update + QUOTA_MARGIN

        def flying_last_version() -> bool:
            return (self.diag is not None and int(self.diag["policy_version"]) >= UPDATES
                    and len(self.stats) >= UPDATES)
        self.assertTrue(self.wait(flying_last_version, 150.0),
                        f"policy_node did not reach version {UPDATES}: versions seen {self.versions_seen}, "
                        f"{len(self.stats)} trainer updates")
        # The node reports once per second: one more report, so its counters include the swap.
        with self.lock:
            n = len(self.versions_seen)
            seen_diag = self.diag
        self.assertTrue(self.wait(lambda: self.diag is not seen_diag, 10.0), "no further /diagnostics")
        self.assertGreaterEqual(n, 2)

        with self.lock:
            stats = list(self.stats)
            versions = list(self.versions_seen)
        rospy.loginfo("check_train_loop: versions on the node %s; trainer updates (update, version, "
                      "batch steps, collecting steps/s, max |dlogp|): %s", versions,
                      [(s.update, s.policy_version, s.batch_steps, f"{s.collect_steps_per_s:.0f}",
                        f"{s.max_logprob_diff:.1e}") for s in stats])
        self.assertEqual(versions, sorted(versions), "the node's policy version went back")
        # /diagnostics comes once a second, and version 0 may last less (256 steps): that the node
        # flew it shows in update 1, whose batch of version-0 steps passes the log-prob check below.
        self.assertLessEqual(versions[0], 1, "the node's first reported version is past the trainer's first update")
        for s in stats:
            self.assertEqual(s.policy_version, s.update)
            self.assertLessEqual(s.max_logprob_diff, LOGPROB_TOL,
                                 f"update {s.update}: trainer vs node log-prob differs by {s.max_logprob_diff}")
            self.assertGreaterEqual(s.batch_steps, steps_per_update)
            self.assertLessEqual(s.batch_steps, quota, f"update {s.update}: more steps than the quota")
            self.assertEqual(s.producers, 1)
            for name in ("lost", "duplicates", "bad_tag", "decode_failures", "wrong_session", "overflow",
                         "context_gaps"):
                self.assertEqual(getattr(s, name), 0, f"update {s.update}: {name} = {getattr(s, name)}")
        self.assertEqual([s.update for s in stats], list(range(1, len(stats) + 1)))
        self.assertTrue(all(b.chunks_received > a.chunks_received for a, b in zip(stats, stats[1:])))

        # The node: every version after 0 came from an announce; it waited at each quota (the
        # simulator with it) and went on with the next version; nothing broke or was refused.
        self.assertEqual(self.diag_value("stream_version"), self.diag_value("policy_version"))
        self.assertGreaterEqual(self.diag_value("stream_adoptions"), UPDATES + 1)
        self.assertGreaterEqual(self.diag_value("withheld_scans"), UPDATES)
        # ... and said so each time (a producer_status on <prefix>STATUS: liveness under loss).
        self.assertGreaterEqual(self.diag_value("stream_statuses"), UPDATES)
        self.assertGreaterEqual(self.diag_value("stream_steps"), UPDATES * steps_per_update)
        for key in ("stream_breaks", "chunk_publish_failures", "announced_loads_refused", "memory_gaps",
                    "unsynced_scans", "nonfinite_outputs", "announces_bad_tag"):
            with self.lock:
                warnings = "\n".join(self.node_warnings[-20:]) or "(none)"
            self.assertEqual(self.diag_value(key), 0,
                             f"policy_node {key} = {self.diag_value(key)}; its warnings:\n{warnings}")
        # The file the node flies is on disk (the trainer prunes all but its newest few, and it may
        # have gone on past UPDATES while the check ran).
        flying = self.diag_value("policy_version")
        self.assertGreaterEqual(flying, UPDATES)
        self.assertTrue(os.path.isfile(os.path.join(out_dir, "weights", f"policy_{flying:06d}.uavw")))


if __name__ == "__main__":
    rospy.init_node("check_train_loop")
    rostest.rosrun("ppo_trainer", "check_train_loop", TrainLoopTest)

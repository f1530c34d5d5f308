"""Fleet benchmark (make bench): launch/fleet.launch with N vehicles in real time (one uav_sim_node,
N policy_nodes flying the shipped weights) on a master of its own, measured over a window that
starts once every policy node publishes setpoints and the start-up has settled:
- realtime overruns: control periods of the simulator that missed their 50 ms slot (its
  ~realtime_overruns topic: ticks that ended after due + period, periods its timer skipped);
- policy overruns: policy ticks slower than 50 ms, scan to setpoint (each node's overruns_total
  on /diagnostics, published once a second, so the window's edges are within ~1 s there);
- CPU per vehicle: CPU seconds (user + system) of the simulator and the policy processes over
  the window / N / wall seconds, in % of one core.
Prints a readable line and BENCH lines. Not pinned to a core: the fleet uses both.
    python scripts/bench_fleet.py [--vehicles 8] [--seconds 60]
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client
from pathlib import Path
from typing import Dict, List

import rospy  # reads ROS_MASTER_URI at init_node, after bench() has set it
from diagnostic_msgs.msg import DiagnosticArray
from std_msgs.msg import UInt64

from ppo_trainer.master_port import master_port

ROOT = Path(__file__).resolve().parents[1]
START_TIMEOUT_S = 180.0  # N policy nodes verify their weights (reference replay) at start
SETTLE_S = 5.0
CALLER = "/bench_fleet"


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


def node_pid(master: str, node: str) -> int:
    _, _, uri = xmlrpc.client.ServerProxy(master).lookupNode(CALLER, node)
    _, _, pid = xmlrpc.client.ServerProxy(uri).getPid(CALLER)
    return int(pid)


class Readings:
    """The simulator's overrun count and each policy node's diagnostics counters, latest values."""

    def __init__(self, policy_names: List[str]) -> None:
        self.lock = threading.Lock()
        self.sim_overruns: int | None = None
        self.policy: Dict[str, Dict[str, int]] = {}
        self.wanted = {f"{name}: policy" for name in policy_names}  # policy_node's status name
        rospy.Subscriber("/uav_sim/realtime_overruns", UInt64, self.on_overruns, queue_size=10)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=100)

    def on_overruns(self, msg: UInt64) -> None:
        with self.lock:
            self.sim_overruns = int(msg.data)

    def on_diagnostics(self, msg: DiagnosticArray) -> None:
        with self.lock:
            for status in msg.status:
                if status.name in self.wanted:
                    values = {v.key: v.value for v in status.values}
                    self.policy[status.name] = {k: int(values[k]) for k in ("setpoints", "overruns_total")}

    def ready(self) -> bool:
        with self.lock:
            return (self.sim_overruns is not None and set(self.policy) == self.wanted
                    and all(p["setpoints"] > 0 for p in self.policy.values()))

    def snapshot(self) -> tuple[int, int]:
        """(simulator overruns, sum of the policy nodes' overruns)."""
        with self.lock:
            return int(self.sim_overruns or 0), sum(p["overruns_total"] for p in self.policy.values())


def bench(vehicles: int, seconds: float, log_path: Path) -> Dict[str, float]:
    port = master_port()
    master = f"http://127.0.0.1:{port}"
    os.environ["ROS_MASTER_URI"] = master
    with open(log_path, "w") as log:
        launch = subprocess.Popen(
            ["roslaunch", "-p", str(port), "--no-summary", str(ROOT / "launch" / "fleet.launch"),
             f"n:={vehicles}", "output:=log"],
            stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        policies = [f"/uav{k}/policy" for k in range(vehicles)]
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            try:
                xmlrpc.client.ServerProxy(master).getSystemState(CALLER)
                break
            except OSError:
                if launch.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("the fleet's master did not come up")
                time.sleep(0.5)
        rospy.init_node("bench_fleet", disable_signals=True)
        readings = Readings(policies)
        while not readings.ready():
            if launch.poll() is not None:
                raise RuntimeError(f"fleet.launch exited {launch.returncode}")
            if time.monotonic() > deadline:
                raise RuntimeError(f"not every policy node published setpoints in {START_TIMEOUT_S:.0f} s")
            time.sleep(0.5)
        time.sleep(SETTLE_S)
        pids = {"sim": [node_pid(master, "/uav_sim")], "policy": [node_pid(master, p) for p in policies]}

        def cpu() -> Dict[str, float]:
            return {group: sum(cpu_seconds(pid) for pid in group_pids) for group, group_pids in pids.items()}

        sim0, pol0 = readings.snapshot()
        cpu0, t0 = cpu(), time.monotonic()
        time.sleep(seconds)
        cpu1, t1 = cpu(), time.monotonic()
        sim1, pol1 = readings.snapshot()
        if launch.poll() is not None:
            raise RuntimeError(f"fleet.launch exited {launch.returncode} during the window")
    finally:
        rospy.signal_shutdown("window measured")
        if launch.poll() is None:
            os.killpg(launch.pid, signal.SIGINT)  # Ctrl-C: every node stops on its own
            try:
                launch.wait(timeout=60)
            except subprocess.TimeoutExpired:
                os.killpg(launch.pid, signal.SIGKILL)
                launch.wait()
    wall = t1 - t0
    per_vehicle = {g: 100.0 * (cpu1[g] - cpu0[g]) / vehicles / wall for g in cpu0}
    return {"wall_s": wall, "realtime_overruns": sim1 - sim0, "policy_overruns": pol1 - pol0,
            "sim_cpu_per_vehicle": per_vehicle["sim"], "policy_cpu_per_vehicle": per_vehicle["policy"],
            "cpu_per_vehicle": per_vehicle["sim"] + per_vehicle["policy"]}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--vehicles", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=60.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["ROS_HOME"] = tmp  # the nodes' logs go with the run
        log_path = Path(tmp) / "roslaunch.log"
        try:
            r = bench(args.vehicles, args.seconds, log_path)
        except RuntimeError as e:
            print(f"bench_fleet: {e}\n{log_path.read_text()[-3000:]}", file=sys.stderr)
            return 1
    n = args.vehicles
    periods = round(r["wall_s"] * 20.0)
    print(f"fleet in real time ({n} vehicles in one uav_sim_node, {n} policy_nodes): over {r['wall_s']:.1f} s "
          f"(~{periods} control periods) {r['realtime_overruns']} simulator periods missed their 50 ms slot, "
          f"{r['policy_overruns']} policy ticks took > 50 ms; CPU per vehicle {r['cpu_per_vehicle']:.2f} % of a core "
          f"(simulator {r['sim_cpu_per_vehicle']:.2f} %, policy {r['policy_cpu_per_vehicle']:.2f} %)")
    for name, unit in (("realtime_overruns", "periods"), ("policy_overruns", "ticks"), ("cpu_per_vehicle", "%"),
                       ("sim_cpu_per_vehicle", "%"), ("policy_cpu_per_vehicle", "%")):
        value = r[name] if unit != "%" else round(r[name], 2)
        print("BENCH " + json.dumps({"name": f"sim.fleet{n}.{name}", "value": value, "unit": unit}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

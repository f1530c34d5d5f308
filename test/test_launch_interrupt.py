"""Ctrl-C on every launch file leaves no process behind (issue 8, 7).

Each launch/*.launch is started with roslaunch on a master port of its own (roslaunch starts that
master) and in a session of its own, as a terminal would run it; once every node it started has
registered with the master, SIGINT goes to roslaunch's process group, as Ctrl-C sends it (all
launches are started at once so that their start-ups overlap; each test interrupts one). Then
roslaunch must exit within EXIT_S without escalating any node to SIGTERM or SIGKILL (each node
stopped on the SIGINT itself), and GONE_S after that no process of the launch may be left: roslaunch, its master,
every node and whatever a node started, found before the interrupt by parent links and after it
also by the sessions they ran in (roslaunch gives every node a session of its own; a child that
outlives its node is re-parented to init but keeps the session). rviz.launch runs on an Xvfb
display started here (a desktop's display outlives the launch too); rviz alone may die before the
interrupt (a warning, see died_on_their_own).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
import warnings
import xmlrpc.client
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterator, List, Set, Tuple

import pytest

from ppo_trainer.master_port import master_port

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "src" / "dual_memory_policy" / "weights" / "dual_gate.uavw"
REGISTER_S = 120.0  # the trainer node imports torch first
EXIT_S = 30.0
GONE_S = 5.0  # a process still there this long after roslaunch exited is left behind
THIRD_PARTY_GUIS = {"rviz"}
URL = "udpm://239.255.76.67:7853?ttl=0&recv_buf_size=8388608"


def launch_args(name: str, tmp: Path) -> List[str]:
    """The arguments each launch file needs to run until interrupted (a new launch file fails
    here until it is given its own)."""
    args: Dict[str, List[str]] = {
        "eval.launch": [f"weights:={SHIPPED}", f"csv:={tmp / 'rows.csv'}", "episodes:=1000"],
        "fleet.launch": ["n:=2"],
        "fly.launch": ["episodes:=0"],
        "fly_policy.launch": ["episodes:=0"],
        "policy.launch": [f"weights:={SHIPPED}"],
        "record.launch": [f"prefix:={tmp / 'bag'}"],
        "rviz.launch": [],
        "sim.launch": [],
        "vehicle.launch": [],  # every argument has a default; the node waits for MAVROS topics
        "train.launch": ["variant:=mlp", "steps_per_update:=256", f"out:={tmp / 'run'}",
                         f"prefix:=LAUNCHINT{os.getpid()}_", f"lcm_url:={URL}"],
    }
    assert name in args, f"launch/{name}: give it its arguments in launch_args"
    return args[name]


def proc_table() -> Dict[int, Tuple[int, int, int, str]]:
    """pid -> (parent, session, start time in ticks, command) of every process now."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace").strip()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "
        table[int(entry)] = (int(fields[1]), int(fields[3]), int(fields[19]), cmd)
    return table


def launch_tree(root: int) -> Set[Tuple[int, int]]:
    """(pid, start time) of root and all its descendants."""
    table = proc_table()
    found, todo = set(), [root]
    while todo:
        pid = todo.pop()
        if pid in table:
            found.add((pid, table[pid][2]))
            todo.extend(p for p, row in table.items() if row[0] == pid)
    return found


def survivors(tree: Set[Tuple[int, int]], sessions: Set[int]) -> List[str]:
    return [f"{pid} {row[3]}" for pid, row in proc_table().items()
            if (pid, row[2]) in tree or row[1] in sessions]


def registered_nodes(master: str) -> Set[str]:
    _, _, state = xmlrpc.client.ServerProxy(master).getSystemState("/launch_interrupt_test")
    return {node for kind in state for _, nodes in kind for node in nodes}


@pytest.fixture(scope="module")
def display() -> Iterator[str]:
    """An Xvfb display of this module's own, stopped after its tests."""
    n = 120 + os.getpid() % 100
    while os.path.exists(f"/tmp/.X{n}-lock"):
        n += 1
    xvfb = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", "640x480x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    time.sleep(1.0)
    assert xvfb.poll() is None, "Xvfb did not start"
    yield f":{n}"
    xvfb.terminate()
    xvfb.wait(timeout=10)


LAUNCHES = sorted(p.name for p in (ROOT / "launch").glob("*.launch"))


@dataclass
class Running:
    proc: subprocess.Popen
    master: str
    wanted: Set[str]  # the nodes of `roslaunch --nodes`, and rosout
    log_path: Path


def start(launch: str, tmp: Path, display: str) -> Running:
    port = master_port()
    master = f"http://127.0.0.1:{port}"
    env = dict(os.environ, ROS_MASTER_URI=master, ROS_HOME=str(tmp / "ros_home"), DISPLAY=display)
    command = [str(ROOT / "launch" / launch), *launch_args(launch, tmp)]
    nodes = subprocess.run(["roslaunch", "--nodes", *command], env=env, capture_output=True, text=True,
                           check=True).stdout.split()
    log_path = tmp / "roslaunch.log"
    with open(log_path, "w") as log:
        proc = subprocess.Popen(["roslaunch", "-p", str(port), *command], cwd=tmp, env=env, stdout=log,
                                stderr=subprocess.STDOUT, start_new_session=True)
    return Running(proc, master, set(nodes) | {"/rosout"}, log_path)


@pytest.fixture(scope="module")
def running(display: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Dict[str, Running]]:
    """Every launch file started at once (each on its own master), so their start-ups overlap;
    each test then interrupts its own."""
    launches: Dict[str, Running] = {}
    try:  # a launch that fails to start must not leave the ones started before it running
        for name in LAUNCHES:
            launches[name] = start(name, tmp_path_factory.mktemp(name.replace(".", "_")), display)
        yield launches
    finally:
        for r in launches.values():
            if r.proc.poll() is None:
                os.killpg(r.proc.pid, signal.SIGKILL)
                r.proc.wait()


def died_on_their_own(r: Running) -> List[str]:
    """The nodes roslaunch saw die before the interrupt. Only rviz may: a GUI on a virtual display
    can crash in its software OpenGL on some machines, which is not what this test is about, so
    its death is a warning (with its log) and the rest of the launch is still checked; any other
    node's death fails the test."""
    out = r.log_path.read_text()
    died = re.findall(r"\[([^][\s]+)-\d+\] process has died", out)  # behind a colour code
    others = [name for name in died if name.rsplit("/", 1)[-1] not in THIRD_PARTY_GUIS]
    assert not others, f"{others} died before the interrupt:\n{out[-3000:]}"
    for name in died:
        logs = sorted({log.resolve() for log in (r.log_path.parent / "ros_home" / "log").glob(
            f"**/{name.replace('/', '-')}-*.log")})
        tails = "\n".join(f"{log}:\n{log.read_text(errors='replace')[-1500:]}" for log in logs)
        warnings.warn(f"{name} died before the interrupt:\n{out[-1500:]}\n{tails}")
    return died


@pytest.mark.parametrize("launch", LAUNCHES)
def test_sigint_stops_every_process_of_the_launch(launch: str, running: Dict[str, Running]) -> None:
    r = running[launch]
    deadline = time.monotonic() + REGISTER_S
    while True:
        assert r.proc.poll() is None, f"roslaunch exited {r.proc.returncode}:\n{r.log_path.read_text()[-3000:]}"
        try:
            missing = r.wanted - registered_nodes(r.master)
        except OSError:
            missing = {"(master not up)"}
        if not missing:
            break
        assert time.monotonic() < deadline, f"not registered in {REGISTER_S} s: {missing}"
        time.sleep(0.5)
    time.sleep(1.0)  # past registration: the nodes' loops are running
    tree = launch_tree(r.proc.pid)
    table = proc_table()
    sessions = {table[pid][1] for pid, _ in tree if pid in table}
    died = died_on_their_own(r)
    # roslaunch, its master, rosout and every node that is still running at least
    assert len(tree) >= len(r.wanted) + 2 - len(died), f"expected {sorted(r.wanted)} and the master: {tree}"
    os.killpg(r.proc.pid, signal.SIGINT)
    r.proc.wait(timeout=EXIT_S)
    out = r.log_path.read_text()
    assert "escalating to" not in out, f"a node ignored SIGINT:\n{out[-3000:]}"
    deadline = time.monotonic() + GONE_S
    while survivors(tree, sessions) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = survivors(tree, sessions)
    assert left == [], f"left behind by {launch} {GONE_S} s after roslaunch exited: {left}\n{out[-2000:]}"

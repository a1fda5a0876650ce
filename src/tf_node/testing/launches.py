"""Every ``roslaunch tf_node X.launch ...`` command that README.md and docs/*.md show, started as a user on a fresh
clone would start it, long enough to see it start (issue #28, item 11; ``make launches``, part of ``make test``).

    python -m tf_node.testing.launches            # all of them; --list: only what would run; -k vdp: a subset

**The fresh clone.** The commands run in a copy of the checkout's layout without ``data/`` (git-ignored, so a
clone has none): a folder of links to every tracked top-level entry of this checkout (config/ and launch/
copied), which is the only ``tf_node`` package the commands see (``ROS_PACKAGE_PATH``; the catkin workspace's
``CMAKE_PREFIX_PATH`` entry is left out so that ``$(find tf_node)`` cannot resolve to the checkout). A config's
``../data/...`` then points into that copy, so a command that needs a data set or a checkpoint that nothing
makes fails here as on a fresh clone. The code, the node executables and the generated messages are the
checkout's own.

**One command.** It runs as ``roslaunch <copy>/launch/X.launch ARGS`` (the same file ``roslaunch tf_node X.launch``
finds) with the working directory at the copy's root (``$PWD``), on a master of its own that roslaunch starts
on a free port. It has started when every node of roslaunch's summary has registered with the master and every
tf_node serves ``~get_status`` (its config, data sets, transfer functions, offline stage, actors and learners are
done or up by then) or logs its offline stage's progress (it has read its data sets); it is then watched for
``HOLD_S`` more seconds and stopped with SIGINT. It fails when a process dies before the stop, a ``[FATAL]``
line is printed, roslaunch exits by itself, it has not started within ``START_TIMEOUT_S``, or a tf_node does not
exit 0 at the stop.

**What the docs leave to the reader** is filled in here, each with its reason (``SUBSTITUTIONS``): a placeholder
(``/path/experiment.yaml``, ``/abs/robot.urdf``) by a file of the package, a bag's path by one in the run's
folder, ``[optional args]`` by one run with all of them (and, if the base command differs, one without),
the web page's port by a free one (two runs at once must not share 8765). A command that needs another beside
it (``web.launch``: a tf_node) gets it first (``COMPANIONS``); two commands of one code block that share a world
(``world_name:=lab``) start together. What cannot run here is listed in ``SKIPPED`` with the reason; every other
command runs, so a new command in the docs is never left out.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import glob
import os
import random
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client
from typing import Callable, Dict, List, Optional, Sequence, Tuple

from tf_node.processes import stop_group, stop_groups
from tf_node.studies.vdp.launcher import StageError, check_node_exit, roslaunch_log_text

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
DOCS = ("README.md", "docs/*.md")
START_TIMEOUT_S = 60.0
"""A command that has not started by then fails (a 2-core machine starting torch, pybullet and a page)."""
HOLD_S = 1.0
"""How long a started command is watched before it is stopped: a node that dies right after its start (a data
set checked when the actors start, a world that fails its first step) does so within this."""
STOP_TIMEOUT_S = 30.0

COMMAND = re.compile(r"roslaunch\s+tf_node\s+")
ANSI = re.compile(r"\x1b\[[0-9;]*m")
DIED = re.compile(r"(REQUIRED process \[(?P<required>[^\]]+)\] has died!|\[(?P<name>[^\]]+)\] process has "
                  r"(died|finished cleanly))")
OFFLINE = re.compile(r"\boffline: update \d+, train loss")
"""tf_node's offline stage has read its data sets and is training: it serves ~get_status only when done."""
FATAL = re.compile(r"^\[FATAL\].*$|^.*\bRLException\b.*$", re.M)


@dataclasses.dataclass(frozen=True)
class Substitution:
    pattern: str
    """A regular expression matched in an argument's value."""
    replacement: str
    """``{package}`` is the fresh clone's root, ``{run}`` the run's own folder."""
    reason: str
    key: str = ""
    """Only for this argument (``urdf``); empty: any."""


SUBSTITUTIONS: Tuple[Substitution, ...] = (
    Substitution(r"\$PWD|\$\(pwd\)", "{package}", "the commands run at the clone's root"),
    Substitution(r"^(/path/experiment\.yaml|my\.yaml)$", "{package}/config/demo_linear.yaml",
                 "a user's own config: the package's demo_linear.yaml stands in"),
    Substitution(r"^\[a\.py, b\.py\]$", "[demo_linear.py]", "a user's own TF files: demo_linear.yaml's stand in"),
    Substitution(r"^/abs/(\w+)\.bag$", "{run}/\\1.bag", "a recording: into the run's folder"),
    Substitution(r"^(/abs/robot\.urdf|\.\.\.)$", "franka_panda/panda.urdf", "a user's robot: the Panda of pybullet_data",
                 "urdf"),
    Substitution(r"^(/abs/controllers\.yaml|\.\.\.)$", "{package}/config/robots/panda_controllers.yaml",
                 "the Panda's ros_control controllers", "controllers"),
    Substitution(r"^\.\.\.$", "joint_state_controller arm_controller", "the Panda's controllers", "spawn"),
    Substitution(r"^(/abs/world\.yaml|\.\.\.)$", "{package}/config/worlds/panda_table.yaml", "the Panda's world",
                 "world"),
    Substitution(r"^\.\.\./", "{package}/config/", "an elided path: the package's config/"),
    Substitution(r"^.*/data/reach/uniform/closed_final\.pt$", "{package}/test/rostest/reach_closed_loop.pt",
                 "make reach trains this net (50 min, the command's code block starts with it): "
                 "reach_closed_loop.test's small net stands in"),
)
PACKAGE_FIND = re.compile(r"\$\((?:rospack )?find tf_node\)")
"""``$(rospack find tf_node)`` (shell) and ``$(find tf_node)`` (roslaunch): the package's folder, replaced before
the command is split into words."""

SKIPPED: Dict[str, str] = {
    "remote_machines.launch": "starts nodes on three other hosts over ssh (<machine> tags): remote_three_hosts.test "
                              "runs the same launch files on namespace hosts",
}
"""Launch files whose documented commands cannot run on one machine, with the reason."""

DROPPED_ARGS: Dict[str, str] = {
    "gui:=true": "the pybullet GUI needs a display",
}
"""Optional arguments left out of the all-options run, with the reason."""

NAMED: Dict[str, str] = {
    "husky_laser_world.launch": "docs/worlds.md's table of robots names it (no command line)",
}
"""Launch files the docs name without a command line: run as ``roslaunch tf_node X.launch``."""

NOT_RUN: Dict[str, str] = {
    "soak.launch": "make soak's own (studies/soak.py writes the config it takes); test_soak_tiny.py starts it",
    "reach_eval_ros.launch": "make reach's evaluation over ROS, of the net make reach trains (50 min)",
    "rl_panda_reach_world.launch": "one world of rl.launch task:=panda_reach (make rl-panda)",
    "rl_ur10_world.launch": "the worlds of rl.launch task:=ur10_reach; rl_small.test starts one",
    "rl_husky_goal_world.launch": "the deprecated name of rl_husky_world.launch (test_launch_files.py)",
    "rl_ur10_reach_world.launch": "the deprecated name of rl_ur10_world.launch (test_launch_files.py)",
}
"""Launch files of launch/ that no documented command starts, with the reason (test_launches_tool.py: every
launch file is run, named, skipped or here)."""

COMPANIONS: Dict[str, str] = {
    "web.launch": "vdp_online.launch",
}
"""A launch file documented as started beside another ("web.launch beside any tf_node"): that one is started
first, on the same master."""

THEN: Dict[str, str] = {
    "vdp_online.launch": "save_checkpoint",
}
"""What is done once a command has started: vdp_online's checkpoint is what docs/vdp.md's vdp_drive.launch loads
(data/vdp/online.pt), written as the docs say (``rosservice call /tf_node/save_checkpoint "path: ''"``)."""

NEEDS: Dict[str, str] = {
    "vdp_drive.launch": "vdp_online.launch",
}
"""Runs after the first run of the other launch file (its ``THEN`` made what this one loads)."""

WEB_PORT_ARGS = {"web.launch": "port", "*": "web_port"}


@dataclasses.dataclass
class Command:
    source: str
    """``docs/vdp.md:35``."""
    text: str
    """The command as the docs show it."""
    launch: str
    args: List[str]
    optional: List[List[str]] = dataclasses.field(default_factory=list)
    """Its ``[optional args]`` groups."""
    block: int = -1
    """The code block it is in (-1: inline code), for commands that share a world."""


@dataclasses.dataclass
class Run:
    commands: List[Command]
    """Started in this order on one master; the first is the one the run is about, or a group."""
    args: List[List[str]]
    notes: List[str]
    name: str = ""
    then: str = ""
    needs: str = ""


# -- extraction -------------------------------------------------------------------------------------------------
def doc_files(root: str = PACKAGE_DIR) -> List[str]:
    files: List[str] = []
    for pattern in DOCS:
        files += sorted(glob.glob(os.path.join(root, pattern)))
    return files


def code_snippets(text: str) -> List[Tuple[int, str, int]]:
    """(line number, code, block index) of every shell line of a fenced block (continuation lines joined) and
    every inline code span (its line breaks made spaces) of a markdown text."""
    snippets: List[Tuple[int, str, int]] = []
    lines = text.split("\n")
    prose: List[Tuple[int, str]] = []
    in_block, block, pending, pending_line = False, -1, "", 0
    for number, line in enumerate(lines, 1):
        if line.lstrip().startswith("```"):
            in_block = not in_block
            block += in_block
            prose.append((number, ""))
            continue
        if in_block:
            if pending:
                pending += " " + line.strip()
            else:
                pending, pending_line = line, number
            if pending.rstrip().endswith("\\"):
                pending = pending.rstrip()[:-1]
                continue
            snippets.append((pending_line, pending, block))
            pending = ""
        else:
            prose.append((number, line))
    joined = "\n".join(line for _, line in prose)
    starts = [0]
    for _, line in prose:
        starts.append(starts[-1] + len(line) + 1)
    for match in re.finditer(r"`([^`]+)`", joined):
        index = max(i for i, start in enumerate(starts) if start <= match.start())
        snippets.append((prose[min(index, len(prose) - 1)][0], match.group(1).replace("\n", " "), -1))
    return snippets


def _cut(command: str) -> str:
    """The command up to a comment or the next shell command, whatever is outside quotes and brackets."""
    quote, depth = "", 0
    for i, char in enumerate(command):
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char == "[":
            depth += 1
        elif char == "]":
            depth = max(0, depth - 1)
        elif depth == 0 and (char == "#" and (i == 0 or command[i - 1].isspace()) or char in ";|&`"):
            return command[:i]
        elif depth == 0 and command[i:i + 3] == "   ":  # a second column of a side-by-side code block
            return command[:i]
    return command


def _split_optional(rest: str) -> Tuple[str, List[str]]:
    """``a:=1 [b:=2 c:=3] [d:="[x]"]`` -> ("a:=1", ["b:=2 c:=3", 'd:="[x]"'])."""
    required, groups, quote, depth, current = [], [], "", 0, ""
    for char in rest:
        if quote:
            quote = "" if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char == "[" and depth == 0 and not current.strip() and (not required or required[-1][-1:].isspace()):
            depth = 1
            current = ""
            continue
        elif char == "[":
            depth += 1
        elif char == "]" and depth == 1:
            groups.append(current.strip())
            depth, current = 0, ""
            continue
        elif char == "]":
            depth -= 1
        if depth:
            current += char
        else:
            required.append(char)
    return "".join(required), groups


def extract(root: str = PACKAGE_DIR) -> List[Command]:
    """Every ``roslaunch tf_node X.launch ...`` of README.md and docs/*.md, in the order they appear, then the
    launch files the docs only name (``NAMED``)."""
    commands = _extract_commands(root)
    for launch, reason in NAMED.items():
        if not any(c.launch == launch for c in commands):
            where = next((f"{os.path.relpath(p, root)}" for p in doc_files(root) if launch in open(p).read()), "")
            if where:
                commands.append(Command(f"{where} (named)", f"roslaunch tf_node {launch}", launch, []))
    return commands


def _extract_commands(root: str) -> List[Command]:
    commands = []
    for path in doc_files(root):
        with open(path) as stream:
            text = stream.read()
        for number, code, block in code_snippets(text):
            for match in COMMAND.finditer(code):
                raw = _cut(code[match.end():]).strip()
                required, optional = _split_optional(PACKAGE_FIND.sub("$PACKAGE", raw))
                words = [w.replace("$PACKAGE", "$(find tf_node)") for w in shlex.split(required)]
                if not words or not words[0].endswith(".launch"):
                    continue
                text_ = "roslaunch tf_node " + " ".join(raw.split())
                groups = [[w.replace("$PACKAGE", "$(find tf_node)") for w in shlex.split(g)] for g in optional]
                commands.append(Command(f"{os.path.relpath(path, root)}:{number}", text_, words[0], words[1:],
                                        groups, block))
    return commands


# -- what runs --------------------------------------------------------------------------------------------------
def substitute(arg: str, package: str, run: str, notes: List[str]) -> str:
    """``key:=value`` with the value's placeholders filled in (``SUBSTITUTIONS``), each noted with its reason."""
    key, assign, value = arg.partition(":=")
    if not assign:
        key, value = "", arg
    value = PACKAGE_FIND.sub(package, value)
    for rule in SUBSTITUTIONS:
        if rule.key and rule.key != key:
            continue
        if re.search(rule.pattern, value):
            new = re.sub(rule.pattern, rule.replacement.replace("{package}", package).replace("{run}", run), value)
            if new != value:
                notes.append(f"{key + assign}{value} -> {new}: {rule.reason}")
                value = new
    return f"{key}{assign}{value}"


def _key(args: Sequence[str]) -> Tuple[str, ...]:
    """Runs with the same arguments once placeholders are filled in are one run."""
    return tuple(sorted(substitute(a, "{package}", "{run}", []) for a in args))


def plan(commands: List[Command]) -> Tuple[List[Run], List[Tuple[Command, str]]]:
    """The runs for the commands (duplicates once), and the commands skipped with the reason."""
    runs: List[Run] = []
    skipped: List[Tuple[Command, str]] = []
    seen = set()
    by_block: Dict[Tuple[str, int], List[Command]] = {}
    for command in commands:
        if command.block >= 0:
            by_block.setdefault((command.source.split(":")[0], command.block), []).append(command)
    grouped = set()
    for members in by_block.values():
        names = {a.split(":=", 1)[1] for c in members for a in c.args if a.startswith("world_name:=")}
        for name in names:  # commands of one block that share a world start together
            group = [c for c in members if f"world_name:={name}" in c.args]
            if len(group) > 1:
                key = tuple((c.launch, _key(c.args)) for c in group)
                grouped.update(id(c) for c in group)
                if key not in seen:
                    seen.add(key)
                    runs.append(Run(group, [list(c.args) for c in group], [f"started together: they share "
                                                                             f"world_name:={name}"]))
    for command in commands:
        if id(command) in grouped:
            continue
        if command.launch in SKIPPED:
            skipped.append((command, SKIPPED[command.launch]))
            continue
        variants = [list(command.args)]
        notes = []
        if command.optional:
            everything = list(command.args)
            for group in command.optional:
                for arg in group:
                    if arg in DROPPED_ARGS:
                        notes.append(f"{arg} left out: {DROPPED_ARGS[arg]}")
                    else:
                        everything.append(arg)
            variants.append(everything)
        for args in variants:
            key = ((command.launch, _key(args)),)
            if key in seen:
                continue
            seen.add(key)
            companions = [Command(command.source, f"roslaunch tf_node {COMPANIONS[command.launch]}",
                                  COMPANIONS[command.launch], [])] if command.launch in COMPANIONS else []
            run = Run(companions + [command], [[] for _ in companions] + [args], list(notes),
                      then=THEN.get(command.launch, ""), needs=NEEDS.get(command.launch, ""))
            if companions:
                run.notes.append(f"started beside {COMPANIONS[command.launch]} (the docs: beside a running tf_node)")
            runs.append(run)
    # THEN once: the first run of its launch file makes what a NEEDS run loads.
    thens = set()
    for run in runs:
        if run.then in thens:
            run.then = ""
        thens.add(run.then)
    # A run of one command that another run starts as a companion, with the same arguments, is that run's part.
    companions = {(c.launch, _key(a)) for r in runs if len(r.commands) > 1 for c, a in zip(r.commands[:-1], r.args)}
    runs = [r for r in runs if len(r.commands) > 1 or r.then or (r.commands[0].launch, _key(r.args[0])) not in companions]
    for i, run in enumerate(runs):
        run.name = f"{i:02d}_" + "+".join(os.path.splitext(c.launch)[0] for c in run.commands)
    return runs, skipped


# -- the fresh clone ------------------------------------------------------------------------------------------------
def tracked_entries(root: str = PACKAGE_DIR) -> List[str]:
    result = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True)
    return sorted({line.split("/", 1)[0] for line in result.stdout.splitlines() if line})


COPIED = ("config", "launch")
"""Copied, not linked: a config's ``../data`` must lead into the clone whether it is read as a path
(tf_node.config.NodeConfig.resolve) or from the folder as a working directory (``make_data``)."""


def make_clone(folder: str, root: str = PACKAGE_DIR) -> str:
    """``folder/tf_node``: the checkout's tracked top-level entries (no data/), linked or copied (``COPIED``)."""
    clone = os.path.join(folder, "tf_node")
    os.makedirs(clone)
    for entry in tracked_entries(root):
        source = os.path.join(root, entry)
        if entry == "data" or not os.path.exists(source):
            continue
        if entry in COPIED:
            shutil.copytree(source, os.path.join(clone, entry))
        else:
            os.symlink(source, os.path.join(clone, entry))
    return clone


def clone_env(clone: str, port: int, run_dir: str) -> Dict[str, str]:
    env = dict(os.environ, ROS_PACKAGE_PATH=clone, ROS_MASTER_URI=f"http://127.0.0.1:{port}",
               ROS_HOME=os.path.join(run_dir, "ros_home"), ROS_LOG_DIR=os.path.join(run_dir, "ros_log"),
               PYTHONUNBUFFERED="1")
    workspace = os.path.realpath(os.path.join(PACKAGE_DIR, ".catkin_ws"))
    env["CMAKE_PREFIX_PATH"] = ":".join(p for p in env.get("CMAKE_PREFIX_PATH", "").split(":")
                                        if p and not os.path.realpath(p).startswith(workspace))
    env.pop("ROS_NAMESPACE", None)
    return env


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


_ports = iter(random.Random(os.getpid()).sample(range(20000, 32000), 12000))
_ports_lock = threading.Lock()


def web_port() -> int:
    """A free port below the kernel's ephemeral range (32768 on): the page binds it seconds after it is chosen, and
    meanwhile the masters and nodes of the runs beside it take ephemeral ports."""
    with _ports_lock:
        for port in _ports:
            with socket.socket() as sock:
                try:
                    sock.bind(("127.0.0.1", port))
                except OSError:
                    continue
                return port
    raise RuntimeError("no free port in 20000-32000")


# -- one run -----------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Result:
    run: Run
    ok: bool
    seconds: float
    started_s: float
    problems: List[str]
    commands: List[str]
    log: str


def summary_nodes(text: str) -> List[Tuple[str, str]]:
    """(node name, pkg/type) of roslaunch's NODES summary."""
    nodes, namespace, inside = [], "/", False
    for line in text.splitlines():
        if line.strip() == "NODES":
            inside = True
            continue
        if not inside:
            continue
        if not line.strip():
            if nodes:
                break
            continue
        match = re.match(r"^    (\S+) \((\S+)\)$", line)
        if match:
            nodes.append((namespace.rstrip("/") + "/" + match.group(1), match.group(2)))
        elif re.match(r"^  (\S+)$", line):
            namespace = line.strip()
        else:
            break
    return nodes


class Launched:
    def __init__(self, launch: str, args: List[str], env: Dict[str, str], log_path: str, cwd: str, wait: bool):
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.command = ["roslaunch"] + (["--wait"] if wait else []) + [launch] + args
        self._log.write(" ".join(shlex.quote(c) for c in self.command) + "\n")
        self._log.flush()
        self.process = subprocess.Popen(self.command, stdout=self._log, stderr=subprocess.STDOUT, env=env, cwd=cwd,
                                        start_new_session=True)
        self.stopping = False
        with _LIVE_LOCK:
            _LIVE.add(self)

    def text(self) -> str:
        with open(self.log_path, errors="replace") as stream:
            return ANSI.sub("", stream.read())

    def stop(self) -> None:
        self.stopping = True
        stop_group(self.process, STOP_TIMEOUT_S)
        self._log.close()
        with _LIVE_LOCK:
            _LIVE.discard(self)


_LIVE: set = set()
"""The roslaunches not stopped yet: each runs in its own session, so a Ctrl-C of this check must end them."""
_LIVE_LOCK = threading.Lock()


def stop_all() -> None:
    with _LIVE_LOCK:
        live = list(_LIVE)
    stop_groups([item.process for item in live], STOP_TIMEOUT_S)


def _registered(uri: str) -> Tuple[set, Dict[str, List[str]]]:
    """The nodes the master knows, and the services of each."""
    master = xmlrpc.client.ServerProxy(uri)
    code, _, state = master.getSystemState("/launch_check")
    if code != 1:
        return set(), {}
    publishers, subscribers, services = state
    nodes, served = set(), {}
    for _, names in publishers + subscribers:
        nodes.update(names)
    for service, names in services:
        nodes.update(names)
        for name in names:
            served.setdefault(name, []).append(service)
    return nodes, served


def _has(registered: set, name: str) -> Optional[str]:
    """The registered node for launch name ``name``: itself, or an anonymous ``name_<suffix>``."""
    if name in registered:
        return name
    return next((n for n in sorted(registered) if n.startswith(name + "_")), None)


def _save_checkpoint(uri: str) -> str:
    env = dict(os.environ, ROS_MASTER_URI=uri)
    result = subprocess.run(["rosservice", "call", "/tf_node/save_checkpoint", "path: ''"], env=env,
                            capture_output=True, text=True, timeout=60)
    if result.returncode != 0 or "success: True" not in result.stdout:
        return f"rosservice call /tf_node/save_checkpoint: {result.stdout.strip()} {result.stderr.strip()}"
    return ""


@dataclasses.dataclass
class Started:
    """A run up to its stop: what :func:`finish` needs."""
    run: Run
    launched: List[Launched]
    problems: List[str]
    commands: List[str]
    started_at: float
    started_s: float


def execute(run: Run, clone: str, folder: str, hold_s: float = HOLD_S,
            start_timeout_s: float = START_TIMEOUT_S) -> Started:
    """Start the run's commands, wait until they have started, watch them ``hold_s`` s; :func:`finish` stops them."""
    run_dir = os.path.join(folder, run.name)
    os.makedirs(run_dir, exist_ok=True)
    env = clone_env(clone, free_port(), run_dir)
    uri = env["ROS_MASTER_URI"]
    started = Started(run, [], [], [], time.monotonic(), float("nan"))
    launched, problems = started.launched, started.problems
    try:
        for i, (command, args) in enumerate(zip(run.commands, run.args)):
            values = [substitute(a, clone, run_dir, run.notes) for a in args]
            launch = command.launch
            if any(a.startswith("web:=true") for a in values) or launch == "web.launch":
                key = WEB_PORT_ARGS.get(launch, WEB_PORT_ARGS["*"])
                if not any(a.startswith(f"{key}:=") for a in values):
                    values.append(f"{key}:={web_port()}")
                    run.notes.append(f"{key}:=<a free port>: runs side by side must not share 8765")
            path = os.path.join(clone, "launch", launch)
            item = Launched(path, values, env, os.path.join(run_dir, f"roslaunch_{i}.log"), clone, wait=i > 0)
            launched.append(item)
            started.commands.append(" ".join(shlex.quote(c) for c in item.command))
            if i < len(run.commands) - 1:  # a companion or a group's earlier member: up before the next
                problem = _wait_started(launched, uri, start_timeout_s, started.started_at)
                if problem:
                    problems.append(problem)
                    break
        if not problems:
            problem = _wait_started(launched, uri, start_timeout_s, started.started_at)
            if problem:
                problems.append(problem)
            else:
                started.started_s = time.monotonic() - started.started_at
                if run.then == "save_checkpoint":
                    failure = _save_checkpoint(uri)
                    if failure:
                        problems.append(failure)
                deadline = time.monotonic() + hold_s
                while time.monotonic() < deadline and not problems:
                    problems += _problems(launched)
                    time.sleep(0.1)
        problems += [p for p in _problems(launched) if p not in problems]
    except BaseException:
        for item in reversed(launched):
            item.stop()
        raise
    for item in launched:
        item.stopping = True
        if item.process.poll() is None:
            item.process.send_signal(signal.SIGINT)
    return started


def finish(started: Started) -> Result:
    """Wait for the run's roslaunches to end (SIGINT sent), and check that every tf_node in them exited 0: a node
    stopped by roslaunch must end cleanly too (issue #28, item 12)."""
    problems = started.problems
    for item in reversed(started.launched):
        item.stop()
    for item in started.launched:
        problems += [p for p in _problems([item], after_stop=True) if p not in problems]
        if not problems:
            ros_log = os.path.join(os.path.dirname(item.log_path), "ros_log")
            try:
                check_node_exit(item.text(), roslaunch_log_text(ros_log, item.process.pid), "tf_node",
                                os.path.basename(item.log_path))
            except StageError as error:
                problems.append(str(error))
    logs = "\n".join(f"--- {item.log_path}\n" + item.text()[-4000:] for item in started.launched)
    return Result(started.run, not problems, time.monotonic() - started.started_at, started.started_s, problems,
                  started.commands, logs)


def _problems(launched: List[Launched], after_stop: bool = False) -> List[str]:
    problems = []
    for item in launched:
        text = item.text()
        for match in FATAL.finditer(text):
            problems.append(f"{os.path.basename(item.log_path)}: {match.group(0).strip()[:300]}")
        if not item.stopping:
            for match in DIED.finditer(text):
                problems.append(f"{os.path.basename(item.log_path)}: {match.group(0)} before the stop")
            if item.process.poll() is not None:
                problems.append(f"{os.path.basename(item.log_path)}: roslaunch exited by itself "
                                f"(exit {item.process.returncode})")
    return problems


def _wait_started(launched: List[Launched], uri: str, timeout_s: float, since: float) -> str:
    """'' once every node of every launch so far is registered and every tf_node serves ~get_status."""
    waiting = "roslaunch's summary"
    while time.monotonic() - since < timeout_s:
        problems = _problems(launched)
        if problems:
            return "; ".join(problems)
        expected = []
        for item in launched:
            nodes = summary_nodes(item.text())
            if not nodes:
                break
            expected += nodes
        else:
            try:
                registered, served = _registered(uri)
            except (OSError, xmlrpc.client.Error):
                registered, served = set(), {}
            missing = [name for name, _ in expected if not _has(registered, name)]
            training = any(OFFLINE.search(item.text()) for item in launched)
            unready = [name for name, kind in expected if kind == "tf_node/tf_node" and _has(registered, name)
                       and f"{name}/get_status" not in served.get(_has(registered, name), []) and not training]
            if not missing and not unready:
                return ""
            waiting = "; ".join(filter(None, [missing and f"not registered: {', '.join(missing)}",
                                              unready and f"no ~get_status yet: {', '.join(unready)}"]))
        time.sleep(0.2)
    return f"not started after {timeout_s:.0f} s ({waiting})"


# -- all of them ---------------------------------------------------------------------------------------------------
def run_all(runs: List[Run], folder: str, jobs: int = 2, hold_s: float = HOLD_S,
            report: Callable[[Result], None] = lambda result: None) -> List[Result]:
    """Every run, ``jobs`` at a time; a run's stop (roslaunch's shutdown, a few seconds) overlaps the next start."""
    clone = make_clone(folder)
    results: Dict[str, Result] = {}
    made: Dict[str, threading.Event] = {launch: threading.Event() for launch in NEEDS.values()}
    """Set once the run that does the launch file's THEN has done it (or failed)."""
    lock = threading.Lock()

    with concurrent.futures.ThreadPoolExecutor(max(1, jobs)) as finishers:
        def end(started: Started) -> None:
            try:
                result = finish(started)
            except Exception as error:  # noqa: BLE001 - the run fails, the others go on and are reported
                result = Result(started.run, False, time.monotonic() - started.started_at, started.started_s,
                                started.problems + [f"the check's own stop failed: {error!r}"], started.commands, "")
            with lock:
                results[started.run.name] = result
                report(result)

        def one(run: Run) -> None:
            if run.needs in made:
                made[run.needs].wait(START_TIMEOUT_S * 3)
            try:
                started = execute(run, clone, folder, hold_s)
            finally:
                if run.then and run.commands[-1].launch in made:
                    made[run.commands[-1].launch].set()
            finishers.submit(end, started).add_done_callback(lambda future: future.result())

        # The runs that make what others need first; the rest in the docs' order.
        first = [r for r in runs if r.then and r.commands[-1].launch in made]
        with concurrent.futures.ThreadPoolExecutor(max(1, jobs)) as starters:
            list(starters.map(one, first + [r for r in runs if r not in first]))
    return [results[r.name] for r in runs]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--list", action="store_true", help="print the runs and the skipped commands, run nothing")
    parser.add_argument("-k", default="", help="only runs whose name or command contains this")
    parser.add_argument("--jobs", type=int, default=2, help="runs at once (each has its own master); default 2")
    parser.add_argument("--hold", type=float, default=HOLD_S, help="seconds a started command is watched")
    parser.add_argument("--keep", default="", help="keep the runs' logs in this folder")
    args = parser.parse_args(argv)
    commands = extract()
    runs, skipped = plan(commands)
    if args.k:
        runs = [r for r in runs if args.k in r.name or any(args.k in c.text for c in r.commands)]
    for command, reason in skipped:
        print(f"skipped {command.source}: {command.text}: {reason}")
    if args.list:
        for run in runs:
            print(f"{run.name}: " + " + ".join(f"{c.source} {c.launch} {' '.join(a)}"
                                               for c, a in zip(run.commands, run.args)))
        return 0
    folder = args.keep or tempfile.mkdtemp(prefix="tf_node_launches.")
    os.makedirs(folder, exist_ok=True)
    started = time.monotonic()

    def report(result: Result) -> None:
        sources = ", ".join(sorted({c.source for c in result.run.commands}))
        state = "ok  " if result.ok else "FAIL"
        print(f"{state} {result.run.name} ({sources}) started in {result.started_s:.1f} s, "
              f"{result.seconds:.1f} s in all", flush=True)
        for note in dict.fromkeys(result.run.notes):
            print(f"       {note}")
        if not result.ok:
            for command in result.commands:
                print(f"       $ {command}")
            for problem in result.problems:
                print(f"       {problem}")
            print(result.log)

    def interrupted(signum, frame):  # the runs' threads would go on past a KeyboardInterrupt: end theirs first
        stop_all()
        raise KeyboardInterrupt

    signal.signal(signal.SIGINT, interrupted)
    results = run_all(runs, folder, args.jobs, args.hold, report)
    failed = [r for r in results if not r.ok]
    print(f"launches: {len(results) - len(failed)} of {len(results)} documented launch commands started "
          f"({len(skipped)} skipped), {time.monotonic() - started:.0f} s"
          + (f"; failed: {', '.join(r.run.name for r in failed)}" if failed else ""))
    if not args.keep and not failed:
        shutil.rmtree(folder, ignore_errors=True)
    elif failed:
        print(f"logs: {folder}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

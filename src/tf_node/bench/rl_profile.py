"""Where make rl's time goes (issue #29): one seed of one task over ROS, as make rl runs it, broken down per process.

    python -m tf_node.bench.rl_profile                                   # make rl-profile: husky_goal, TD3, 3,000 steps
    python -m tf_node.bench.rl_profile --task ur10_reach --algorithm sac --env_steps 5000 --out /tmp/profile

The seed runs through ``tf_node.studies.rl.ours.run_seed`` with the study's config (``config/rl_full.yaml``'s task,
its hyperparameters, ``launch/rl.launch``), only the step budget reduced. Meanwhile a thread of this process reads
``/proc/PID/stat`` (utime, stime) of every process under roslaunch and of the private master every
``--period`` s, and ``/proc/stat`` for the whole machine; a rospy subscriber keeps tf_node's last
``~learner_stats`` (the learners' time counters: sampling, update, publish, paced, idle, loop) and ``~status``
(the learner pids, the actors' waits on the rate limiter).

Processes are grouped as: ``tf_node (actors)``, the node's own process (its actors run in its subscribers'
receive threads); ``learner N``; ``tf_node helpers`` (the forkserver, the checkpoint writer); one group per world
namespace (``world0``, ``world1``: every node in it); ``ROS`` (roslaunch, roscore, rosmaster, rosout). Each group's
CPU seconds and share of one core are given over the whole launch and over the learning window (from the first
~learner_stats with an update to the last one, about what make rl's wall per 1,000 env steps measures).

Writes OUT/profile.json and OUT/profile.png (CPU share per process, user and system stacked; the learner's loop
time stacked by what it did). On a shared machine the figures are noisy: the JSON says the load and how many
cores the rest of the machine used meanwhile.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import textwrap
import threading
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__)))))
"""The checkout itself (the catkin workspace's package only links some of its folders: no data/ there)."""
TICKS = os.sysconf("SC_CLK_TCK")
ACTORS, HELPERS, ROS = "tf_node (actors)", "tf_node helpers", "ROS"
LEARNER_PARTS = ("sample_s", "update_s", "publish_s", "paced_s", "idle_s")


# -- /proc ------------------------------------------------------------------------------------------------------
@dataclasses.dataclass
class ProcStat:
    pid: int
    comm: str
    ppid: int
    utime: int
    """Clock ticks in user mode."""
    stime: int
    """Clock ticks in kernel mode."""
    starttime: int
    """Ticks after boot when it started: a pid seen again with another start is another process."""


def parse_stat(text: str) -> ProcStat:
    """One ``/proc/PID/stat`` line (proc(5)); the command name may hold spaces and parentheses."""
    head, _, rest = text.rpartition(")")
    pid, _, comm = head.partition(" (")
    fields = rest.split()
    # rest starts at field 3 (state): ppid is field 4, utime 14, stime 15, starttime 22
    return ProcStat(int(pid), comm, int(fields[1]), int(fields[11]), int(fields[12]), int(fields[19]))


def read_stat(pid: int) -> Optional[ProcStat]:
    try:
        with open(f"/proc/{pid}/stat") as stream:
            return parse_stat(stream.read())
    except (OSError, ValueError, IndexError):
        return None  # gone meanwhile


def machine_ticks() -> Tuple[int, int]:
    """(busy, all) clock ticks of every CPU together since boot, from /proc/stat's first line."""
    with open("/proc/stat") as stream:
        values = [int(v) for v in stream.readline().split()[1:]]
    idle = values[3] + (values[4] if len(values) > 4 else 0)  # idle + iowait
    return sum(values) - idle, sum(values)


def descendants(parents: Dict[int, int], roots: Iterable[int]) -> List[int]:
    """Every pid under ``roots`` (the roots included) in a pid -> parent pid map."""
    children: Dict[int, List[int]] = {}
    for pid, parent in parents.items():
        children.setdefault(parent, []).append(pid)
    found, stack = [], [r for r in roots if r in parents]
    while stack:
        pid = stack.pop()
        found.append(pid)
        stack.extend(children.get(pid, ()))
    return found


def _args(pid: int) -> List[str]:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as stream:
            return [a.decode(errors="replace") for a in stream.read().split(b"\0") if a]
    except OSError:
        return []


def _namespace(pid: int, args: Sequence[str]) -> str:
    """A ROS node's namespace: its ``__ns:=`` argument, else ROS_NAMESPACE of its environment ("" for none)."""
    for arg in args:
        if arg.startswith("__ns:="):
            return arg[len("__ns:="):].strip("/")
    try:
        with open(f"/proc/{pid}/environ", "rb") as stream:
            for entry in stream.read().split(b"\0"):
                if entry.startswith(b"ROS_NAMESPACE="):
                    return entry.decode(errors="replace").split("=", 1)[1].strip("/")
    except OSError:
        pass
    return ""


@dataclasses.dataclass
class Seen:
    """One process of the run as the sampler saw it."""

    pid: int
    ppid: int
    comm: str
    args: List[str]
    namespace: str
    samples: List[Tuple[float, int, int]] = dataclasses.field(default_factory=list)
    """(time.monotonic(), utime, stime) at each sample it was alive."""

    def ticks_between(self, start: float, end: float) -> Tuple[int, int]:
        """(user, system) ticks it used from ``start`` to ``end``: from its last sample at or before each
        (a process first seen after ``start`` started after it: all of its ticks count)."""
        before = [s for s in self.samples if s[0] <= start]
        upto = [s for s in self.samples if s[0] <= end]
        if not upto:
            return 0, 0
        base = before[-1] if before else (start, 0, 0)
        return upto[-1][1] - base[1], upto[-1][2] - base[2]


def group_of(seen: Seen, learner_pids: Sequence[int], node_pid: Optional[int], parents: Dict[int, int]) -> str:
    """The report's group of one process (the module docstring's list)."""
    if seen.pid in learner_pids:
        return f"learner {list(learner_pids).index(seen.pid)}"
    if seen.pid == node_pid:
        return ACTORS
    if any("multiprocessing.forkserver" in arg or "multiprocessing.resource_tracker" in arg for arg in seen.args):
        return HELPERS  # started for the node's learners, but not its children (the forkserver is re-parented)
    ancestor = parents.get(seen.pid)
    while ancestor is not None and node_pid is not None:
        if ancestor == node_pid:
            return HELPERS
        ancestor = parents.get(ancestor)
    if seen.namespace:
        return seen.namespace.split("/")[0]
    return ROS


def node_pid_of(processes: Iterable[Seen], node_name: str = "tf_node") -> Optional[int]:
    return next((p.pid for p in processes if f"__name:={node_name}" in p.args), None)


class Sampler:
    """Samples the CPU ticks of every process under ``roots`` (their descendants found anew each time) and of the
    machine, every ``period`` s, in a thread, until :meth:`stop` or until ``alive()`` is false."""

    def __init__(self, roots: Sequence[int], period: float = 0.25, alive=lambda: True, rescan: int = 4):
        self.roots, self.period, self.alive, self.rescan = list(roots), period, alive, max(1, rescan)
        """Every ``rescan``-th sample reads all of /proc for new processes; the others only the known ones."""
        self._known: Dict[int, int] = {}
        self._count = 0
        self.processes: Dict[Tuple[int, int], Seen] = {}
        self.parents: Dict[int, int] = {}
        self.machine: List[Tuple[float, int, int]] = []
        self.started = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rl-profile-sampler", daemon=True)

    def start(self) -> "Sampler":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(10.0)

    def sample(self) -> None:
        now = time.monotonic()
        stats = {}
        if self._count % self.rescan == 0:
            for entry in os.listdir("/proc"):
                if entry.isdigit():
                    stat = read_stat(int(entry))
                    if stat is not None:
                        stats[stat.pid] = stat
            self.parents.update({pid: stat.ppid for pid, stat in stats.items()})
            self._known = {pid: stats[pid].starttime for pid in
                           descendants({pid: stat.ppid for pid, stat in stats.items()}, self.roots)}
        else:
            stats = {pid: stat for pid, stat in ((pid, read_stat(pid)) for pid in self._known) if stat is not None}
        self._count += 1
        for pid in self._known:
            stat = stats.get(pid)
            if stat is None or stat.starttime != self._known[pid]:
                continue  # gone (or the pid reused) since the last full scan
            key = (pid, stat.starttime)
            if key not in self.processes:
                args = _args(pid)
                self.processes[key] = Seen(pid, stat.ppid, stat.comm, args, _namespace(pid, args))
            self.processes[key].samples.append((now, stat.utime, stat.stime))
        busy, total = machine_ticks()
        self.machine.append((now, busy, total))

    def _run(self) -> None:
        while not self._stop.is_set():
            self.sample()
            if not self.alive():
                break
            self._stop.wait(self.period)


# -- tf_node's counters over ROS -------------------------------------------------------------------------------
class Counters:
    """The last ``~learner_stats`` per learner and the last ``~status`` of tf_node, with when they came."""

    def __init__(self, node: str = "/tf_node"):
        import rospy
        from tf_node.msg import LearnerStats, NodeStatus

        self.learners: Dict[int, Any] = {}
        self.first: Dict[int, Any] = {}
        """Each learner's first message with an update: the learning window's start."""
        self.first_update: Optional[float] = None
        self.last_stats: Optional[float] = None
        self.status = None
        rospy.init_node("rl_profile", anonymous=True, disable_signals=True)
        self._subscribers = [rospy.Subscriber(f"{node}/learner_stats", LearnerStats, self._on_learner, queue_size=20),
                             rospy.Subscriber(f"{node}/status", NodeStatus, self._on_status, queue_size=5)]

    def _on_learner(self, msg) -> None:
        now = time.monotonic()
        self.learners[msg.learner] = msg
        if msg.updates and msg.learner not in self.first:
            self.first[msg.learner] = msg
        if msg.updates and self.first_update is None:
            self.first_update = now
        self.last_stats = now

    def _on_status(self, msg) -> None:
        self.status = msg

    def close(self) -> None:
        import rospy

        rospy.signal_shutdown("rl_profile done")  # the run's master may be gone already: nothing to unregister from


# -- the report ---------------------------------------------------------------------------------------------------
def process_rows(processes: Iterable[Seen], learner_pids: Sequence[int], parents: Dict[int, int],
                 windows: Dict[str, Tuple[float, float]]) -> List[Dict[str, Any]]:
    """Per group: its pids and commands, and per window its CPU seconds (user, system) and share of one core."""
    processes = list(processes)
    node = node_pid_of(processes)
    groups: Dict[str, List[Seen]] = {}
    for seen in processes:
        groups.setdefault(group_of(seen, learner_pids, node, parents), []).append(seen)
    rows = []
    for name, members in groups.items():
        row: Dict[str, Any] = {"process": name, "pids": sorted(m.pid for m in members),
                               "commands": sorted({m.comm for m in members}),
                               "members": [{"pid": m.pid, "args": " ".join(m.args)[:160]} for m in members]}
        for window, (start, end) in windows.items():
            user = sum(m.ticks_between(start, end)[0] for m in members) / TICKS
            system = sum(m.ticks_between(start, end)[1] for m in members) / TICKS
            span = max(1e-9, end - start)
            row[window] = {"cpu_s": user + system, "user_s": user, "system_s": system,
                           "share_of_core": (user + system) / span}
        rows.append(row)
    order = {ACTORS: 0, HELPERS: 2, ROS: 4}
    rows.sort(key=lambda r: (order.get(r["process"], 1 if r["process"].startswith("learner") else 3), r["process"]))
    return rows


def snap(times: Sequence[float], start: float, end: float) -> Tuple[float, float]:
    """A window moved onto sample times: each end to the last sample at or before it (the start to the first
    sample if none is before it), so CPU ticks and seconds cover the same span."""
    before = [t for t in times if t <= start]
    upto = [t for t in times if t <= end]
    return (before[-1] if before else times[0]), (upto[-1] if upto else times[0])


def machine_cores(machine: List[Tuple[float, int, int]], start: float, end: float) -> Optional[float]:
    """Busy cores of the whole machine, on average, between two sample times."""
    inside = [m for m in machine if start <= m[0] <= end]
    if len(inside) < 2:
        return None
    (t0, busy0, _), (t1, busy1, _) = inside[0], inside[-1]
    return (busy1 - busy0) / TICKS / max(1e-9, t1 - t0)


def learner_breakdown(msg, since=None) -> Dict[str, Any]:
    """One learner's counters (a ~learner_stats message), or their growth after the message ``since``: seconds,
    each part's share of its loop, ms per update."""
    names = LEARNER_PARTS + ("loop_s",)
    values = {name: float(getattr(msg, name)) - (float(getattr(since, name)) if since is not None else 0.0)
              for name in names}
    loop = values["loop_s"]
    values["other_s"] = max(0.0, loop - sum(values[name] for name in LEARNER_PARTS))
    updates = int(msg.updates) - (int(since.updates) if since is not None else 0)
    return {"updates": updates, "seconds": values,
            "share_of_loop": {name: value / loop for name, value in values.items() if name != "loop_s"} if loop else {},
            "ms_per_update": {"update": 1000 * values["update_s"] / updates,
                              "sample": 1000 * values["sample_s"] / updates,
                              "publish": 1000 * values["publish_s"] / updates,
                              "busy": 1000 * (values["update_s"] + values["sample_s"] + values["publish_s"]) / updates}
            if updates else {}}


def plot(result: Dict[str, Any], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    window = "learning" if result["windows"].get("learning") else "run"
    rows = result["processes"]
    figure, (left, right) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [max(3, len(rows)), 2]})
    x = np.arange(len(rows))
    user = [r[window]["user_s"] / result["windows"][window]["seconds"] for r in rows]
    system = [r[window]["system_s"] / result["windows"][window]["seconds"] for r in rows]
    left.bar(x, user, label="user", color="tab:blue")
    left.bar(x, system, bottom=user, label="system", color="tab:orange")
    for i, (u, s) in enumerate(zip(user, system)):
        left.annotate(f"{u + s:.2f}", (i, u + s), ha="center", va="bottom", fontsize=8)
    labels = [r["process"] for r in rows]
    busy, ours = result.get("machine", {}).get("busy_cores", {}).get(window), \
        result.get("machine", {}).get("this_run_cores", {}).get(window)
    if busy is not None and ours is not None:  # the other work on the machine meanwhile, for the contention
        left.bar([len(rows)], [max(0.0, busy - ours)], color="lightgrey", hatch="//", label="rest of the machine")
        left.annotate(f"{max(0.0, busy - ours):.2f}", (len(rows), max(0.0, busy - ours)), ha="center", va="bottom",
                      fontsize=8)
        labels.append("rest of the machine")
    left.set_xticks(np.arange(len(labels)))
    left.set_xticklabels(labels, rotation=20, fontsize=8)
    left.set_ylabel(f"share of one core ({window} window, {result['windows'][window]['seconds']:.0f} s)")
    left.set_title(f"{result['task']} {result['algorithm'].upper()}, {result['env_steps']:,} env steps: CPU per process",
                   fontsize=9)
    left.legend(fontsize=8)
    learners = [learner["learning"] for learner in result["learners"]]
    bottom = np.zeros(len(learners))
    parts = ("update_s", "sample_s", "publish_s", "other_s", "paced_s", "idle_s")
    for part in parts:
        values = np.array([l["share_of_loop"].get(part, 0.0) for l in learners])
        right.bar(np.arange(len(learners)), values, bottom=bottom, label=part[:-2])
        bottom += values
    right.set_xticks(np.arange(len(learners)))
    right.set_xticklabels([f"learner {i}\n{l['ms_per_update'].get('update', float('nan')):.2f} ms/update"
                           for i, l in enumerate(learners)], fontsize=8)
    right.set_ylim(0, 1.0)
    right.set_ylabel("share of its loop (learning window)")
    right.set_title("the learner's own counters", fontsize=9)
    right.legend(fontsize=7, loc="upper right")
    figure.text(0.01, 0.01, "\n".join(textwrap.wrap(result["note"], 200)), fontsize=6)
    figure.tight_layout(rect=(0, 0.06, 1, 1))
    figure.savefig(path, dpi=100)
    plt.close(figure)


def run(task: str, algorithm: str, env_steps: int, seed: int, study_path: str, out: str, work_dir: str,
        period: float) -> Dict[str, Any]:
    from tf_node.studies.rl import ours
    from tf_node.studies.rl.study import load_study

    study = load_study(study_path)
    if task not in study.tasks:
        raise SystemExit(f"--task {task}: {study_path} has tasks {', '.join(study.tasks)}")
    base = study.tasks[task]
    if algorithm not in base.algorithms:
        raise SystemExit(f"--algorithm {algorithm}: {study_path}'s {task} runs {', '.join(base.algorithms)}")
    if env_steps <= base.hyper.learning_starts:
        raise SystemExit(f"--env_steps {env_steps}: must exceed learning_starts {base.hyper.learning_starts}, "
                         f"or the learner never updates")
    config = dataclasses.replace(base.for_algorithm(algorithm), env_steps=env_steps, final_eval_episodes=5)
    load_start, started = list(os.getloadavg()), time.strftime("%Y-%m-%d %H:%M:%S")
    own_start = os.times()
    probes: Dict[str, Any] = {}

    def on_launch(launch, master) -> None:
        probes["launch_started"] = time.monotonic()
        probes["sampler"] = Sampler([launch.process.pid, master.process.pid], period, launch.alive).start()
        probes["counters"] = Counters()

    try:
        result = ours.run_seed(task, config, seed, work_dir, on_launch=on_launch)
    finally:
        if "sampler" in probes:
            probes["sampler"].stop()
        if "counters" in probes:
            probes["counters"].close()
    sampler, counters = probes["sampler"], probes["counters"]
    own_end = os.times()
    end = sampler.machine[-1][0]
    windows = {"run": (probes["launch_started"], end)}
    if counters.first_update is not None and counters.last_stats is not None:
        windows["learning"] = (counters.first_update, counters.last_stats)
    windows = {name: snap([m[0] for m in sampler.machine], *span) for name, span in windows.items()}
    status = counters.status
    learner_pids = [int(p) for p in status.learner_pids] if status is not None else []
    load_end = list(os.getloadavg())
    machine = {name: machine_cores(sampler.machine, *span) for name, span in windows.items()}
    rows = process_rows(sampler.processes.values(), learner_pids, sampler.parents, windows)
    ours_cores = {name: sum(r[name]["share_of_core"] for r in rows) for name in windows}
    note = (f"One run on a shared machine ({os.cpu_count()} cores, other engineers' jobs beside it): load average "
            f"{load_start[0]:.2f} at the start, {load_end[0]:.2f} at the end; the rest of the machine used "
            + ", ".join(f"{(machine[n] or 0) - ours_cores[n]:.2f} cores in the {n} window" for n in windows)
            + ". Noisy: compare shares within this run, not with another run's.")
    return {
        "command": "python -m tf_node.bench.rl_profile " + " ".join(sys.argv[1:]),
        "started": started, "note": note,
        "machine": {"cpus": os.cpu_count(), "load_average_at_start": load_start, "load_average_at_end": load_end,
                    "busy_cores": machine, "this_run_cores": ours_cores},
        "task": task, "algorithm": algorithm, "seed": seed, "env_steps": env_steps, "study": study_path,
        "windows": {name: {"seconds": span[1] - span[0], "from_launch_s": span[0] - probes["launch_started"]}
                    for name, span in windows.items()},
        "seed_result": {"wall_s_per_1k_env_steps": result["wall_s_per_1k_env_steps"],
                        "gradient_steps": result["gradient_steps"], "run_s": result["run_s"],
                        "final_success_rate_5_episodes": result["final"]["success_rate"]},
        "processes": rows,
        "learners": [{"whole_run": learner_breakdown(counters.learners[i]),
                      "learning": learner_breakdown(counters.learners[i], counters.first.get(i))}
                     for i in sorted(counters.learners)],
        "actors": ({"rate_limiter_waits": int(status.actor_waits), "rate_limiter_wait_s": float(status.actor_wait_s),
                    "rate_limiter_timeouts": int(status.actor_wait_timeouts), "actor_steps": int(status.actor_steps)}
                   if status is not None else {}),
        "sampling": {"period_s": period, "samples": len(sampler.machine),
                     "profiler_cpu_s": (own_end.user - own_start.user) + (own_end.system - own_start.system),
                     "why": "/proc/PID/stat utime + stime of every process under roslaunch and roscore, the "
                            "learner's and actors' counters from tf_node's ~learner_stats and ~status"},
    }


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="husky_goal")
    parser.add_argument("--algorithm", default="td3")
    parser.add_argument("--env_steps", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--study", default=os.path.join(PACKAGE_DIR, "config", "rl_full.yaml"))
    parser.add_argument("--out", default=os.path.join(PACKAGE_DIR, "results", "rl"))
    parser.add_argument("--work_dir", default=os.path.join(PACKAGE_DIR, "data", "rl", "profile"))
    parser.add_argument("--period", type=float, default=0.25, help="seconds between /proc samples")
    args = parser.parse_args(argv)
    result = run(args.task, args.algorithm, args.env_steps, args.seed, args.study, args.out, args.work_dir,
                 args.period)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "profile.json"), "w") as stream:
        json.dump(result, stream, indent=1)
    plot(result, os.path.join(args.out, "profile.png"))
    window = "learning" if "learning" in result["windows"] else "run"
    print(f"{result['task']} {result['algorithm']}, {result['env_steps']} env steps, {window} window "
          f"{result['windows'][window]['seconds']:.1f} s:")
    for row in result["processes"]:
        print(f"  {row['process']:<18} {row[window]['cpu_s']:7.2f} CPU s  {row[window]['share_of_core']:5.2f} of a core")
    for i, learner in enumerate(learner["learning"] for learner in result["learners"]):
        shares = ", ".join(f"{k[:-2]} {v:.0%}" for k, v in learner["share_of_loop"].items())
        print(f"  learner {i}: {learner['updates']} updates, {shares}; "
              f"{learner['ms_per_update'].get('update', float('nan')):.2f} ms per update")
    print(f"  actors: {result['actors']}")
    print(f"  {result['note']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

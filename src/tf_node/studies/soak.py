"""The soak (issue #14 item 7, ``make soak``): the VDP online loop for a long time under every fault at once.

On a private roscore (a free port): the bullet Husky in real time and tf_node (a learner process, automatic
checkpoints every ``--checkpoint_every_s``, the TF file watched), launched by roslaunch. Meanwhile this process

- edits the TF file every ``--edit_every_s``: a syntax error and the working file in turn (tf_node keeps the
  last good version running and reloads the fixed one);
- fuzzes every topic tf_node and the world subscribe to every ``--fuzz_every_s`` (:mod:`tf_node.ros.fuzz`;
  ``/clock`` excepted: a fuzzed clock jumps every node's time, which is the fault suite's business);
- kills the learner process with SIGKILL every ``--kill_every_s``;
- samples every ``--sample_s`` tf_node's resident memory, threads and open file descriptors (its own and its
  children's: learner, checkpoint writer, forkserver) and its ``~status``.

At the end tf_node writes every actor step's timing (``timing_log``); the actor loop's p99 is computed per
``--window_s`` window and judged against ``--reference_runs`` fault-free runs of the same loop. In every run the
actor runs at SCHED_FIFO ``--realtime_priority`` (10), as make bench's does; 0 measures the normal class.
Written: ``<out>/summary.json`` and ``<out>/soak.png``.

python -m tf_node.studies.soak --out results/reliability --minutes 30          # make soak
python -m tf_node.studies.soak --out /tmp/soak --minutes 1 --kill_every_s 20 --window_s 20   # a short run
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from typing import Any, Dict, List, Optional

import numpy as np
import yaml
from tqdm import tqdm

from tf_node.processes import stop_group
from tf_node.studies.vdp.launcher import StageError, check_node_exit, package_path, roslaunch_log_text

FLAT_SPAN = 3
"""Threads and descriptors count as flat while they stay within this many of each other after the first window:
a learner restart holds a pipe and a thread or two for a moment, a leak climbs without end."""

BROKEN = "\ndef broken(:\n    pass  # soak: a syntax error, fixed at the next edit\n"


def _proc_figures(pid: int) -> Dict[str, float]:
    """RSS (MB), threads and open file descriptors of ``pid``; zeros if it is gone."""
    try:
        with open(f"/proc/{pid}/status") as stream:
            fields = dict(line.split(":", 1) for line in stream if ":" in line)
        rss = float(fields["VmRSS"].split()[0]) / 1024.0
        threads = int(fields["Threads"])
        fds = len(os.listdir(f"/proc/{pid}/fd"))
        return {"rss_mb": rss, "threads": threads, "fds": fds}
    except (OSError, KeyError, ValueError):
        return {"rss_mb": 0.0, "threads": 0, "fds": 0}


def _children(pid: int) -> List[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as stream:
            return [int(p) for p in stream.read().split()]
    except OSError:
        return []


def node_config(work: str, args, checkpoint_every_s: Optional[float] = None) -> str:
    with open(package_path("config", "vdp_online.yaml")) as stream:
        config = yaml.safe_load(stream)
    config.pop("evaluation", None)
    tf_file = os.path.join(work, "vdp_husky.py")
    shutil.copy(package_path("transfer_functions", "vdp_husky.py"), tf_file)
    config["learners"].update({"mode": "process", "max_updates_per_s": 500.0})
    config["replay"] = {"capacity": 5000, "min_size": 250}
    config["transfer"].update({"files": [tf_file], "watch": True, "watch_period_s": 1.0})
    config.update({"checkpoint_path": os.path.join(work, "checkpoints", "soak.pt"),
                   "checkpoint_every_s": float(args.checkpoint_every_s if checkpoint_every_s is None
                                               else checkpoint_every_s), "checkpoint_keep": 3,
                   "load_checkpoint": "", "timing_log": os.path.join(work, "timing.npz"), "stats_rate_hz": 1.0})
    config["actors"]["timing_log_size"] = int(60 * args.minutes * 60 + 10000)  # 50 Hz with room to spare
    # The actor at the scheduling class make bench measures it at (config/bench.yaml): on two cores the faults'
    # work (the checkpoint writer, the learner's restart, this process's fuzzing) otherwise takes the actor's
    # core mid-step, and the soak would measure the machine's scheduler rather than tf_node. 0: normal class.
    config["actors"]["realtime_priority"] = int(args.realtime_priority)
    path = os.path.join(work, "tf_node.yaml")
    with open(path, "w") as stream:
        yaml.safe_dump(config, stream)
    return path


def _launched(core, work: str, config: str, body, exits: Optional[List[str]] = None):
    """``body()`` while the soak's launch file (the bullet Husky and tf_node) runs on ``core``, a private
    roscore that every run shares: this process's rospy node can only ever talk to one master. A tf_node that
    did not exit 0 at the end (roslaunch exits 0 whatever it did) is said in ``exits``."""
    launch = None
    try:
        log = open(os.path.join(work, "roslaunch.log"), "w")
        launch = subprocess.Popen(["roslaunch", "--wait", package_path("launch", "soak.launch"), f"config:={config}"],
                                  env=core.env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        return body()
    finally:
        if launch is not None:
            stop_group(launch, 60.0)
        if launch is not None and exits is not None:
            log.close()
            with open(os.path.join(work, "roslaunch.log"), errors="replace") as stream:
                console = stream.read()
            try:
                check_node_exit(console, roslaunch_log_text(core.env["ROS_LOG_DIR"], launch.pid), "tf_node",
                                os.path.join(work, "roslaunch.log"))
            except StageError as error:
                exits.append(str(error))


def _wait_running() -> None:
    import rospy

    from tf_node.ros import faults

    if not rospy.core.is_initialized():
        rospy.init_node("soak", disable_signals=True)
    faults.wait_status("/tf_node", lambda s: s.phase == "running" and s.replay_size > 10, 120.0)


def reference(core, args) -> List[Dict[str, Any]]:
    """The same loop without any fault, ``--reference_runs`` times for ``--reference_minutes`` each, a fresh
    world and node per run: the run-to-run spread the soak's windows are judged against. (make bench's spread
    is of another loop: the benchmark's echo world and 3-float TF, 0.1 ms; this one runs the Husky in bullet
    and the VDP TFs, 0.5 ms.) No automatic checkpoints: a checkpoint is one of the soak's loads."""
    runs = []
    for index in tqdm(range(args.reference_runs), desc="soak reference (no faults)", unit="run",
                      disable=args.reference_runs == 0):
        work = tempfile.mkdtemp(prefix="tf_node-soak-reference-")
        config = node_config(work, args, checkpoint_every_s=0.0)

        def wait() -> None:
            _wait_running()
            time.sleep(60.0 * args.reference_minutes)

        exits: List[str] = []
        _launched(core, work, config, wait, exits)
        if exits:
            raise StageError(f"soak reference run {index}: {exits[0]}")
        windows = loop_windows(os.path.join(work, "timing.npz"), 60.0 * args.reference_minutes + 60.0)
        if windows:
            runs.append(dict(windows[0], run=index))
        shutil.rmtree(work, ignore_errors=True)
    return runs


def run(out: str, args) -> Dict[str, Any]:
    from tf_node.ros.master import PrivateMaster

    work = tempfile.mkdtemp(prefix="tf_node-soak-")
    core = PrivateMaster(work)
    try:
        runs = reference(core, args)
        config = node_config(work, args)
        exits: List[str] = []
        summary = _launched(core, work, config, lambda: drive(work, args), exits)
    finally:
        core.close()
    # A tf_node that did not end cleanly (issue #28: an abort at exit, -6) is a crash of the soak's node.
    summary["crashes"] += [{"t": summary.get("seconds", 0.0), "what": f"tf_node at the end: {e}"} for e in exits]
    summary["reference_runs"] = runs
    summary.update(finish(work, args, summary))
    os.makedirs(out, exist_ok=True)
    plot(summary, os.path.join(out, "soak.png"), args.window_s)
    summary["plot"] = os.path.join(out, "soak.png")
    summary.pop("samples")  # the plot has them; the JSON keeps the figures
    path = os.path.join(out, "summary.json")
    with open(path + ".tmp", "w") as stream:  # atomically: a soak stopped while writing keeps the last one
        json.dump(summary, stream, indent=2)
    os.replace(path + ".tmp", path)
    if summary.get("timing_log_missing") and os.path.isfile(os.path.join(work, "roslaunch.log")):
        shutil.copy(os.path.join(work, "roslaunch.log"), os.path.join(out, "roslaunch.log"))  # to find out why
    shutil.rmtree(work, ignore_errors=True)
    return summary


def loop_windows(timing: str, window_s: float) -> List[Dict[str, Any]]:
    """The actor loop's median, p99 and max per ``window_s`` of the node's own clock (its timing log)."""
    windows: List[Dict[str, Any]] = []
    if not os.path.exists(timing):
        return windows
    with np.load(timing) as data:
        rows = data["actor_0"]
        scheduling = str(data["scheduling"][0]) if "scheduling" in data else ""
    loop = rows[:, :4].sum(axis=1) * 1000.0
    clock = np.cumsum(rows[:, :5].sum(axis=1))
    for start in np.arange(0.0, clock[-1] if len(clock) else 0.0, window_s):
        inside = (clock >= start) & (clock < start + window_s)
        if inside.sum() > 10:
            windows.append({"start_s": float(start), "steps": int(inside.sum()),
                            "loop_ms_median": float(np.median(loop[inside])),
                            "loop_ms_p99": float(np.percentile(loop[inside], 99)),
                            "loop_ms_max": float(loop[inside].max()), "scheduling": scheduling})
    return windows


def drive(work: str, args) -> Dict[str, Any]:
    from tf_node.ros import faults

    _wait_running()
    pid = faults.node_pid("/tf_node")
    world_pid = faults.node_pid("/husky/bullet_sim")
    tf_file = os.path.join(work, "vdp_husky.py")
    with open(tf_file) as stream:
        good = stream.read()
    topics = faults.subscriptions(["/tf_node", "/husky/bullet_sim"])
    started = time.monotonic()
    end = started + 60.0 * args.minutes
    next_edit, next_fuzz, next_kill = started + args.edit_every_s, started + args.fuzz_every_s, started + args.kill_every_s
    next_sample = started
    broken = False
    samples, events = [], []
    kills, fuzzed, edits, crashes = 0, 0, 0, []
    while time.monotonic() < end:
        now = time.monotonic()
        if not faults.alive(pid):
            crashes.append({"t": now - started, "what": "tf_node"})
            break
        if not faults.alive(world_pid):
            crashes.append({"t": now - started, "what": "bullet_sim"})
            break
        if now >= next_edit:
            broken = not broken
            with open(tf_file, "w") as stream:
                stream.write(good + (BROKEN if broken else ""))
            edits += 1
            next_edit += args.edit_every_s
        if now >= next_fuzz:
            sent = faults.fuzz(topics, rate_hz=200.0, skip=["/clock"])
            fuzzed += sum(sent.values())
            events.append({"t": time.monotonic() - started, "what": "fuzz", "messages": sum(sent.values())})
            next_fuzz += args.fuzz_every_s
        if now >= next_kill:
            status = faults.status_of("/tf_node")
            if status is not None and status.learner_pids and status.learner_pids[0] \
                    and faults.kill9(status.learner_pids[0]):
                kills += 1
                events.append({"t": now - started, "what": "learner killed", "pid": status.learner_pids[0]})
            next_kill += args.kill_every_s
        if now >= next_sample:
            status = faults.status_of("/tf_node", timeout=2.0)
            row = {"t": now - started, **_proc_figures(pid)}
            for child in _children(pid):
                figures = _proc_figures(child)
                row["rss_mb_children"] = row.get("rss_mb_children", 0.0) + figures["rss_mb"]
                row["threads_children"] = row.get("threads_children", 0) + figures["threads"]
                row["fds_children"] = row.get("fds_children", 0) + figures["fds"]
            if status is not None:
                row.update(actor_steps=status.actor_steps, learner_updates=status.learner_updates,
                           learner_restarts=sum(status.learner_restarts), stopped=len(status.learners_stopped),
                           checkpoints_written=status.checkpoints_written, checkpoints_failed=status.checkpoints_failed,
                           replay_inserted=status.replay_inserted, samples_rejected=status.samples_rejected,
                           flawed=len(status.flawed), parameter_version=status.parameter_version)
            samples.append(row)
            next_sample += args.sample_s
        time.sleep(0.05)
    with open(tf_file, "w") as stream:
        stream.write(good)
    final = faults.status_of("/tf_node")
    return {"samples": samples, "events": events, "kills": kills, "fuzzed_messages": fuzzed, "tf_edits": edits,
            "crashes": crashes, "final_status": {
                "actor_steps": final.actor_steps, "learner_updates": final.learner_updates,
                "learner_restarts": list(final.learner_restarts), "learners_stopped": list(final.learners_stopped),
                "checkpoints_written": final.checkpoints_written, "checkpoints_failed": final.checkpoints_failed,
                "replay_inserted": final.replay_inserted, "samples_rejected": final.samples_rejected,
                "rejected_reasons": list(final.rejected_reasons), "parameter_version": final.parameter_version,
                "transfer_functions": list(final.transfer_functions)} if final else {},
            "seconds": time.monotonic() - started}


def finish(work: str, args, summary: Dict[str, Any]) -> Dict[str, Any]:
    """Figures over the samples and the timing log; the checkpoints left are loaded back (each one checked)."""
    import torch

    from tf_node.core import checkpoints

    samples = summary["samples"]
    after5 = [s for s in samples if s["t"] >= min(300.0, args.window_s)] or samples
    rss = np.array([s["rss_mb"] + s.get("rss_mb_children", 0.0) for s in after5])
    threads = np.array([s["threads"] for s in after5])
    fds = np.array([s["fds"] for s in after5])
    result: Dict[str, Any] = {
        "rss_growth_after_first_window": float(rss[-1] / rss[0] - 1.0) if len(rss) and rss[0] else None,
        "rss_mb_first_last": [float(rss[0]), float(rss[-1])] if len(rss) else [],
        "threads_min_max": [int(threads.min()), int(threads.max())] if len(threads) else [],
        "fds_min_max": [int(fds.min()), int(fds.max())] if len(fds) else [],
    }
    loaded, problems = 0, []
    for path in checkpoints.newest_first(os.path.join(work, "checkpoints", "soak.pt")):
        try:
            checkpoints.check_file(path)
            torch.load(path, weights_only=True)
            loaded += 1
        except Exception as error:  # noqa: BLE001
            problems.append(f"{path}: {error}")
    result["checkpoints_loaded_back"] = loaded
    result["checkpoint_problems"] = problems
    windows = loop_windows(os.path.join(work, "timing.npz"), args.window_s)
    result["actor_loop_windows"] = windows
    if not windows:
        # tf_node writes its timing log when it shuts down: none means it did not get there (killed by roslaunch's
        # escalation, or hung). Said here, and the loop target fails rather than pass over no window at all.
        result["timing_log_missing"] = True
    runs = summary.get("reference_runs") or []
    if runs:
        p99 = [r["loop_ms_p99"] for r in runs]
        result["reference_p99_ms_min_max"] = [float(min(p99)), float(max(p99))]
        # Each window's p99 against the fault-free runs' largest: "within their spread" (a window may be faster
        # than the fastest reference run; the faults are meant to cost nothing, not to speed the loop up).
        result["windows_p99_over_reference_max"] = [w["loop_ms_p99"] / max(p99) for w in windows]
    # The log runs on until the node has stopped: a last window much shorter than the others holds the shutdown
    # (the world gone, the learners being stopped), not the soak, and is shown but not judged.
    full = np.median([w["steps"] for w in windows]) if windows else 0
    for window in windows:
        window["partial"] = bool(window["steps"] < 0.5 * full)
    final = summary.get("final_status") or {}
    steps, inserted = final.get("actor_steps", 0), final.get("replay_inserted", 0)
    rejected = final.get("samples_rejected", 0)
    # Each actor step stores one sample (the supervisor reads the same message) unless its target is rejected;
    # a rejected state is not a step. What remains: samples in an actor's backlog, or lost.
    result["samples_lost"] = max(0, steps - inserted - rejected)
    result["samples_lost_note"] = ("actor steps - replay inserts - rejected samples at the end (an upper bound: "
                                   "rejected states are not steps, and up to 64 samples may wait in the backlog)")
    result["targets"] = {
        "rss_growth_le_5_percent": result["rss_growth_after_first_window"] is not None
        and result["rss_growth_after_first_window"] <= 0.05,
        "no_crash": not summary["crashes"],
        "learners_not_given_up": not final.get("learners_stopped"),
        # Flat: after the first window, no more than FLAT_SPAN apart (a restart's pipes and threads come and go).
        "threads_flat": bool(len(threads)) and int(threads.max() - threads.min()) <= FLAT_SPAN,
        "fds_flat": bool(len(fds)) and int(fds.max() - fds.min()) <= FLAT_SPAN,
    }
    if runs:
        result["targets"]["actor_loop_p99_within_reference_spread"] = bool(windows) and all(
            ratio <= 1.0 for ratio, window in zip(result["windows_p99_over_reference_max"], windows)
            if not window["partial"])
    keys = ("minutes", "edit_every_s", "fuzz_every_s", "kill_every_s", "checkpoint_every_s", "sample_s", "window_s",
            "reference_runs", "reference_minutes", "realtime_priority")
    result["command"] = f"python -m tf_node.studies.soak --out {args.out} " + " ".join(
        f"--{k} {getattr(args, k)}" for k in keys)
    result["machine"] = {"cpus": os.cpu_count(), "platform": platform.platform(), "load_average": os.getloadavg()}
    result["parameters"] = {k: getattr(args, k) for k in keys}
    return result


def plot(summary: Dict[str, Any], path: str, window_s: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = summary["samples"]
    t = np.array([s["t"] for s in samples]) / 60.0
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    series = [("RSS, MB (node + children)", [s["rss_mb"] + s.get("rss_mb_children", 0.0) for s in samples]),
              ("threads (node)", [s["threads"] for s in samples]),
              ("open file descriptors (node)", [s["fds"] for s in samples]),
              ("learner restarts", [s.get("learner_restarts", 0) for s in samples]),
              ("checkpoints written", [s.get("checkpoints_written", 0) for s in samples])]
    for axis, (title, values) in zip(axes.flat, series):
        axis.plot(t, values)
        axis.set_title(title, fontsize=9)
    axis = axes.flat[5]
    windows = summary.get("actor_loop_windows", [])
    if windows:
        # each window's p99 drawn across its whole span (a step plot alone ends at the last window's start)
        edges = [w["start_s"] / 60.0 for w in windows] + [(windows[-1]["start_s"] + window_s) / 60.0]
        values = [w["loop_ms_p99"] for w in windows]
        axis.step(edges, values + values[-1:], where="post", label="soak")
    spread = summary.get("reference_p99_ms_min_max")
    if spread:
        axis.axhspan(spread[0], spread[1], color="tab:green", alpha=0.3,
                     label=f"{len(summary['reference_runs'])} fault-free runs")
        axis.legend(fontsize=7)
    axis.set_title(f"actor loop p99 per {window_s:.0f} s window, ms", fontsize=9)
    for a in axes[-1]:
        a.set_xlabel("minutes")
    fig.suptitle(f"soak: {summary['seconds'] / 60:.1f} min, {summary['kills']} learner kills, "
                 f"{summary['tf_edits']} TF edits, {summary['fuzzed_messages']} fuzzed messages, "
                 f"{len(summary['crashes'])} crashes", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/reliability")
    parser.add_argument("--minutes", type=float, default=30.0)
    parser.add_argument("--edit_every_s", type=float, default=10.0)
    parser.add_argument("--fuzz_every_s", type=float, default=60.0)
    parser.add_argument("--kill_every_s", type=float, default=300.0)
    parser.add_argument("--checkpoint_every_s", type=float, default=60.0)
    parser.add_argument("--sample_s", type=float, default=5.0)
    parser.add_argument("--window_s", type=float, default=300.0)
    parser.add_argument("--reference_runs", type=int, default=3,
                        help="fault-free runs of the same loop first: the spread each window's p99 is judged against")
    parser.add_argument("--reference_minutes", type=float, default=2.0)
    parser.add_argument("--realtime_priority", type=int, default=10,
                        help="the actor's SCHED_FIFO priority in every run (as make bench's); 0: the normal class")
    args = parser.parse_args(argv)
    summary = run(args.out, args)
    print(json.dumps({k: summary.get(k) for k in ("seconds", "kills", "tf_edits", "fuzzed_messages", "crashes",
                                                  "rss_growth_after_first_window", "threads_min_max", "fds_min_max",
                                                  "reference_p99_ms_min_max", "windows_p99_over_reference_max",
                                                  "samples_lost", "checkpoints_loaded_back", "targets")}, indent=1))
    sys.exit(0 if not summary["crashes"] else 1)


if __name__ == "__main__":
    main()

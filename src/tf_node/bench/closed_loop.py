"""One closed loop of the actor-loop benchmark, and what its measured window says.

:func:`run_closed_loop` starts a tf_node (config/bench.yaml, TFs transfer_functions/bench_loop.py, the
configuration of :func:`closed_loop_config`) with m actors and n learners on a private roscore, and m
world-state nodes (:mod:`tf_node.bench.world_client`, own processes) that publish a state, wait for the action
and publish the next one; it returns tf_node's timing log and the world nodes' round trips.
:func:`summarize_config` turns them into the figures of one configuration, :func:`long_steps` says why the
long steps were long. The sweep (:mod:`tf_node.bench.run`) and ``make bench-web`` (:mod:`tf_node.bench.web`)
run it.
"""
from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from typing import Any, Callable, ContextManager, Dict, List, Optional

import numpy as np
import yaml

from tf_node.bench import floors
from tf_node.processes import stop_process
from tf_node.ros.master import PrivateMaster
from tf_node.typed_config import merge

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BASE_CONFIG = os.path.join(PACKAGE_DIR, "config", "bench.yaml")
TF_NODE = os.path.join(PACKAGE_DIR, "scripts", "tf_node")
STAGES = ("receive", "compute", "publish", "save", "others")


def variant_flags(variant: str) -> set:
    """A configuration's variant (``default`` or flags joined by ``+``) as its set of flags."""
    return set(variant.split("+")) - {"", "default"}


def closed_loop_config(index: int, hidden: List[int], actors: int, learners: int, mode: str, warmup: int,
                       steps: int, variant: str, timing_path: str) -> Dict[str, Any]:
    """tf_node's configuration for :func:`run_closed_loop`: config/bench.yaml with the model, the learners, the
    world namespaces and the variant's flags."""
    flags = variant_flags(variant)
    with open(BASE_CONFIG) as stream:
        config = yaml.safe_load(stream)
    config = merge(config, {"model": {"hidden": list(hidden)},
                             "learners": {"count": learners, "mode": mode},
                             "actors": {"namespaces": [f"/w{index}_{i}" for i in range(actors)],
                                        "timing_log_size": 4 * (warmup + steps) + 1000},
                             "timing_log": timing_path,
                             # The "queued_publish" variant is rospy's default publisher (queue + writer thread),
                             # the design before ros.synchronous_publish; everything else publishes synchronously.
                             "ros": {"synchronous_publish": "queued_publish" not in flags}})
    if "normal_class" in flags:
        config = merge(config, {"actors": {"realtime_priority": 0}})
    if "timing_detail" in flags:
        config = merge(config, {"actors": {"timing_detail": True}})
    return config


def run_closed_loop(core: PrivateMaster, workdir: str, index: int, hidden: List[int], actors: int, learners: int,
                    mode: str, warmup: int, steps: int, variant: str = "",
                    beside: Optional[Callable[[str], ContextManager[Any]]] = None) -> Dict[str, Any]:
    """One tf_node with ``actors`` world nodes; returns the raw measurements of the measured window.

    The world nodes share the actors' cores (config actors.cpus), SCHED_BATCH (:func:`floors.world_placement`): the two
    take turns in the loop. ``variant`` is ``default`` or flags joined by ``+``: ``world_on_learner_core`` puts
    the world nodes on the learners' cores instead, at the normal class, which gives the actor a core of its own
    and the learner a share of one; ``queued_publish`` is rospy's default publisher; ``normal_class`` runs the
    actors at the normal class instead of config/bench.yaml's ``actors.realtime_priority``; ``timing_detail``
    records each step's context switches (``long_steps`` then says what the long steps did; the two
    ``getrusage`` calls cost about 9 us of the round trip here, so the other configurations go without).
    ``beside(node_name)``, a context manager, runs something beside the loop (the web page, ``make
    bench-web``): entered once tf_node is started, before the world nodes, left after they are done."""
    import rosparam

    name = f"bench_node_{index}"
    beside_learner = "world_on_learner_core" in variant_flags(variant)
    timing_path = os.path.join(workdir, f"timing_{index}.npz")
    config = closed_loop_config(index, hidden, actors, learners, mode, warmup, steps, variant, timing_path)
    namespaces = config["actors"]["namespaces"]
    world_cpus = config["learners" if beside_learner else "actors"].get("cpus", [])
    rosparam.upload_params(f"/{name}", config)
    log = open(os.path.join(workdir, f"{name}.log"), "w")
    node = subprocess.Popen([sys.executable, TF_NODE, f"__name:={name}"], env=core.env, stdout=log,
                            stderr=subprocess.STDOUT)
    clients, outs = [], []
    extra = contextlib.ExitStack()
    try:
        if beside is not None:
            extra.enter_context(beside(name))
        for i, ns in enumerate(namespaces):
            out = os.path.join(workdir, f"rtt_{index}_{i}.npz")
            outs.append(out)
            clients.append(subprocess.Popen(
                [sys.executable, "-m", "tf_node.bench.world_client", "client", "--ns", ns, "--warmup", str(warmup),
                 "--steps", str(steps), "--seed", str(index * 10 + i), "--status", f"/{name}/get_status",
                 "--timeout", "400", "--out", out], env=core.env, stdout=log, stderr=subprocess.STDOUT,
                preexec_fn=lambda: floors.world_placement(world_cpus, batch=not beside_learner)))
        for client in clients:
            client.wait(600)
    finally:
        for client in clients:
            if client.poll() is None:
                client.kill()
        extra.close()
        stop_process(node, 60)
        log.close()
    bad = [c.returncode for c in clients if c.returncode]
    if bad or not os.path.exists(timing_path) or node.returncode != 0:
        raise RuntimeError(f"closed loop {name} failed (clients {bad}, tf_node exit code {node.returncode}, "
                           f"timing log {'present' if os.path.exists(timing_path) else 'missing'}); see {log.name}")
    worlds = []
    for out in outs:
        with np.load(out) as data:
            worlds.append({k: data[k] for k in data.files})
    with np.load(timing_path) as data:
        timing = [data[f"actor_{i}"] for i in range(actors)]
        columns = [str(c) for c in data["columns"]]
        scheduling = [str(s) for s in data["scheduling"]]
    return {"worlds": worlds, "timing": timing, "columns": columns, "scheduling": scheduling, "warmup": warmup,
            "steps": steps}


def window_rates(raw: Dict[str, Any]) -> Dict[str, float]:
    steps_per_s, updates = 0.0, []
    for world in raw["worlds"]:
        snaps = world["snapshots"]
        if len(snaps) >= 2:
            seconds = snaps[-1, 0] - snaps[0, 0]
            steps_per_s += len(world["rtt"]) / seconds
            if snaps[0, 2] >= 0:
                updates.append((snaps[-1, 2] - snaps[0, 2]) / seconds)
    return {"actor_steps_per_s": steps_per_s, "learner_updates_per_s": float(np.mean(updates)) if updates else 0.0}


def summarize_config(raw: Dict[str, Any]) -> Dict[str, Any]:
    rows = raw["timing"][0]
    rows = rows[raw["warmup"]:raw["warmup"] + raw["steps"]]  # the measured window's steps
    stages = {name: floors.percentiles(rows[:, i]) for i, name in enumerate(STAGES)}
    world = raw["worlds"][0]
    return {"actor_loop_ms": floors.percentiles(rows[:, :4].sum(axis=1)),
            "stages_ms": stages,
            "roundtrip_ms": floors.percentiles(world["rtt"]),
            "steps_measured": int(len(rows)), "resent": int(world["resent"]),
            "scheduling": raw["scheduling"][0], "long_steps": long_steps(rows, raw["columns"]),
            **window_rates(raw)}


LONG_STEP_MS = 1.0


def long_steps(rows: np.ndarray, columns: List[str]) -> Dict[str, Any]:
    """Why the steps over :data:`LONG_STEP_MS` took long, from the actor's ``timing_detail`` columns: another
    task took the core (``preempted``: an involuntary context switch during the step), the step blocked
    (``waited``: a voluntary one: the interpreter lock, a lock, a socket) or neither (it computed, or the VM
    stopped the core: the guest cannot see that). The same for the longest step alone."""
    loop = rows[:, :4].sum(axis=1) * 1e3
    long = loop > LONG_STEP_MS
    out: Dict[str, Any] = {"threshold_ms": LONG_STEP_MS, "count": int(long.sum())}
    if "preempted" not in columns or not len(rows):
        return out
    p, w = columns.index("preempted"), columns.index("waited")
    preempted, waited = rows[:, p] > 0, rows[:, w] > 0
    out.update({"preempted": int((long & preempted).sum()), "waited": int((long & waited).sum()),
                "neither": int((long & ~preempted & ~waited).sum())})
    i = int(np.argmax(loop))
    out["longest"] = {"ms": float(loop[i]), "preempted": int(rows[i, p]), "waited": int(rows[i, w])}
    return out

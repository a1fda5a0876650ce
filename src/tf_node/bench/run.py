"""The actor-loop benchmark (issue 6; thesis section 5, figures 7 and 8): ``make bench``.

On a private roscore (a free port, so runs stay isolated) it starts, per configuration, a tf_node
(config/bench.yaml, TFs transfer_functions/bench_loop.py) with m actors and n learners learning, and m
world-state nodes (:mod:`tf_node.bench.world_client`, own processes) that publish a state, wait for the
action and publish the next one. tf_node writes every actor step's stages (receive, compute, publish, save,
others) at shutdown; the world nodes write their round trips and read the learner updates from
``~get_status`` at the start and the end of the measured window. In the same run it measures the floors
(:mod:`tf_node.bench.floors`): bare rospy ping-pong (unpinned, and placed as the loop is), the same ping-pong
with an echo that runs the model's forward, bare forward, bare training step.

python -m tf_node.bench.run --out results/bench            # the full sweep (about 13 minutes here)
python -m tf_node.bench.run --out /tmp/bench --tiny        # a smoke run (make test)
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import time
from typing import Any, Callable, ContextManager, Dict, List, Optional

import numpy as np
import yaml

from tf_node.bench import floors
from tf_node.ros.master import PrivateMaster
from tf_node.typed_config import merge

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
BASE_CONFIG = os.path.join(PACKAGE_DIR, "config", "bench.yaml")
TF_NODE = os.path.join(PACKAGE_DIR, "scripts", "tf_node")
STAGES = ("receive", "compute", "publish", "save", "others")

# The thesis's figures (section 5, NVIDIA TITAN GPU, one actor and one learner).
THESIS = {"actor_loop_ms": {"mean": 1.0, "max": 5.0}, "min_iteration_ms": 1.0, "rate_hz": 500,
          "widths": [25, 500], "depths": [1, 20], "largest_params": 5e6}
TARGETS = {"actor_loop_median_ms": 0.25, "actor_loop_p99_ms": 1.0, "actor_loop_max_ms": 5.0,
           "roundtrip_ratio": 1.5, "learner_fraction": 0.70}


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
        node.send_signal(signal.SIGINT)
        try:
            node.wait(60)
        except subprocess.TimeoutExpired:
            node.kill()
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


def _window_rates(raw: Dict[str, Any]) -> Dict[str, float]:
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
            **_window_rates(raw)}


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


def plan(tiny: bool) -> Dict[str, Any]:
    if tiny:
        # One configuration: a second one (the timing_detail variant) cost make test 24 s, and its parts are unit
        # tested apart (closed_loop_config's flags, long_steps, the actor's timing_detail columns).
        return {"configs": [([50] * 3, "process", 1, ["width", "depth"])], "scaling": [(2, 1)],
                "warmup": 300, "steps": 300, "floor_steps": 300, "train_s": 0.5, "key_repeats": 0}
    configs = [([w] * 3, "process", 1, ["width"] + (["depth"] if w == 50 else [])) for w in (25, 50, 100, 200, 500)]
    configs += [([50] * d, "process", 1, ["depth"]) for d in (1, 2, 5, 10, 20) if d != 3]
    configs += [([500] * 20, "process", 1, ["largest"])]
    configs += [([50] * 3, "thread", 1, ["learner_design"]), ([50] * 3, "process", 0, ["learner_design"]),
                ([50] * 3, "process", 1, ["learner_design"], "queued_publish"),
                ([50] * 3, "process", 1, ["placement"], "world_on_learner_core"),
                # why the long steps are long: the key configuration with the context switches per step, at
                # SCHED_FIFO and at the normal class
                ([50] * 3, "process", 1, ["scheduling"], "normal_class"),
                ([50] * 3, "process", 1, ["scheduling"], "timing_detail"),
                ([50] * 3, "process", 1, ["scheduling"], "normal_class+timing_detail"),
                # the thesis's design: a learner thread, rospy's queued publisher, the normal class
                ([50] * 3, "thread", 1, ["learner_design"], "queued_publish+normal_class+timing_detail")]
    # The key configuration is measured again key_repeats times, spread over the run (the machine's speed drifts
    # by tens of percent within minutes here), and its verdict is the median over all its measurements.
    # 15,000 steps: a window of about 3 s at ~5,000 steps/s, over which the learner's rate is read.
    return {"configs": configs, "scaling": [(m, n) for n in (1, 2) for m in (1, 2, 4)],
            "warmup": 1000, "steps": 15000, "floor_steps": 3000, "train_s": 2.0, "key_repeats": 4}


def key_of(result: Dict[str, Any]) -> Dict[str, Any]:
    """The sweep's measurement of the key configuration: 3x50, one process learner, no variant."""
    return next(c for c in result["configs"] if c["width"] == 50 and c["depth"] == 3
                and c["learner_mode"] == "process" and c.get("variant", "default") == "default")


def target_of(name: str, targets: Dict[str, float] = TARGETS) -> float:
    """The target of a key check (both round-trip ratios have the one ratio target)."""
    return targets["roundtrip_ratio" if name.startswith("roundtrip_ratio") else name]


def judged(name: str, value: float) -> List[Any]:
    """``[value, met]``: the learner fraction is a floor, every other figure a ceiling."""
    target = target_of(name)
    return [value, value >= target if name == "learner_fraction" else value <= target]


def key_figures(entry: Dict[str, Any]) -> Dict[str, float]:
    """The figures the targets judge, of one measurement of the key configuration."""
    loop = entry["actor_loop_ms"]
    return {"actor_loop_median_ms": loop["median"], "actor_loop_p99_ms": loop["p99"],
            "actor_loop_max_ms": loop["max"], "roundtrip_ratio": entry["roundtrip_ratio"],
            "roundtrip_ratio_placed": entry["roundtrip_ratio_placed"],
            "roundtrip_ratio_forward_echo": entry["roundtrip_ratio_forward_echo"],
            "learner_fraction": entry["learner_updates_per_s"] / entry["bare_learner_updates_per_s"]}


def key_checks(entry: Dict[str, Any]) -> Dict[str, Any]:
    return {name: judged(name, value) for name, value in key_figures(entry).items()}


def repeat_checks(entries: List[Dict[str, Any]]) -> Dict[str, Any]:
    """The key configuration's verdict over all its measurements in one run: the median of each figure, except
    the actor loop's maximum, which is the largest of them all."""
    per = [key_figures(e) for e in entries]
    checks = {}
    for name in per[0]:
        values = [p[name] for p in per]
        checks[name] = judged(name, float(np.max(values)) if name == "actor_loop_max_ms" else float(np.median(values)))
    checks["measurements"] = len(entries)
    return checks


def fastest_floor_ratio(keys: List[Dict[str, Any]], everything: List[Dict[str, Any]]) -> Dict[str, float]:
    """A conservative reading of the ratio, reported beside the check: the key configuration's round-trip
    median (median over its measurements) against the fastest rospy floor measured anywhere in the run, as if
    the machine had been in its fastest state throughout the key measurements."""
    roundtrip = float(np.median([k["roundtrip_ms"]["median"] for k in keys]))
    forward = float(np.median([k["floor_forward_ms"]["median"] for k in keys]))
    fastest = min(min(c["floor_rospy_roundtrip_ms"]["median"], c["floor_rospy_placed_roundtrip_ms"]["median"])
                  for c in everything)
    return {"roundtrip_median_ms": roundtrip, "fastest_rospy_floor_ms": fastest, "forward_floor_ms": forward,
            "ratio": roundtrip / (fastest + forward)}


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description="tf_node actor-loop benchmark")
    parser.add_argument("--out", default="results/bench")
    parser.add_argument("--tiny", action="store_true", help="one config, short runs: checks that it works")
    parser.add_argument("--steps", type=int, default=0, help="measured closed-loop steps per config")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--report", metavar="JSON", help="only redraw the plots and the table from a result file")
    args = parser.parse_args(argv)
    if args.report:
        with open(args.report) as stream:
            result = json.load(stream)
        folder = os.path.dirname(os.path.abspath(args.report))
        plot(result, folder)
        write_table(result, folder)
        return 0
    from tqdm import tqdm

    spec = plan(args.tiny)
    with open(BASE_CONFIG) as stream:
        base_actors = yaml.safe_load(stream).get("actors") or {}
    actor_cpus = base_actors.get("cpus", [])
    steps = args.steps or spec["steps"]
    out_dir = os.path.abspath(args.out)
    workdir = os.path.join(out_dir, "tmp")
    shutil.rmtree(workdir, ignore_errors=True)
    os.makedirs(workdir, exist_ok=True)
    started = time.time()
    core = PrivateMaster(workdir)
    configs, scaling, key_repeats = [], [], []
    repeats = spec["key_repeats"]
    total = len(spec["configs"]) + len(spec["scaling"]) + repeats
    try:
        with tqdm(total=total, desc="bench", unit="run", file=sys.stdout) as bar:
            index = 0

            def closed(hidden, mode, learners, actors=1, variant=""):
                nonlocal index
                index += 1
                return run_closed_loop(core, workdir, index, hidden, actors, learners, mode, spec["warmup"], steps,
                                       variant)

            def measured(hidden, mode, learners, sweeps, variant=""):
                width, depth = hidden[0], len(hidden)
                # the placed floor's echo node runs at the class the actor runs at in this configuration
                realtime = 0 if "normal_class" in variant_flags(variant) else int(base_actors.get("realtime_priority", 0))

                def pings():
                    plain = floors.rospy_floor_samples(core.env, workdir, steps=spec["floor_steps"])
                    placed = floors.rospy_floor_samples(core.env, workdir, steps=spec["floor_steps"],
                                                        cpus=actor_cpus, realtime=realtime) if actor_cpus else plain
                    forward_echo = floors.rospy_floor_samples(core.env, workdir, steps=spec["floor_steps"],
                                                              cpus=actor_cpus or None, realtime=realtime,
                                                              forward=hidden)
                    return plain, placed, forward_echo

                bar.set_postfix_str(f"{depth}x{width} {mode if learners else 'no'} learner: floors")
                model = floors.model_for(hidden)
                forward = floors.forward_floor(hidden)
                bare = floors.training_floor(hidden, seconds=spec["train_s"])
                before = pings()
                bar.set_postfix_str(f"{depth}x{width} {mode if learners else 'no'} learner: closed loop")
                entry = {"width": width, "depth": depth, "params": sum(p.numel() for p in model.parameters()),
                         "learner_mode": mode if learners else "none", "learners": learners, "actors": 1,
                         "variant": variant or "default",
                         "sweeps": sweeps, **summarize_config(closed(hidden, mode, learners, variant=variant))}
                # The rospy floor right before and right after the loop, pooled: its median moves by up to 2x
                # between measurements minutes apart on this VM, so one measurement before would set the ratio.
                after = pings()
                ping, ping_placed, forward_echo = (floors.percentiles(np.concatenate([b, a]))
                                                   for b, a in zip(before, after))
                entry["floor_rospy_before_after_median_ms"] = [float(np.median(before[0]) * 1e3),
                                                               float(np.median(after[0]) * 1e3)]
                entry["floor_rospy_roundtrip_ms"] = ping
                entry["floor_forward_ms"] = forward
                entry["roundtrip_ratio"] = entry["roundtrip_ms"]["median"] / (ping["median"] + forward["median"])
                # the same ratio against a ping-pong placed like the loop (world node and actor on one core)
                entry["floor_rospy_placed_roundtrip_ms"] = ping_placed
                entry["roundtrip_ratio_placed"] = entry["roundtrip_ms"]["median"] / (ping_placed["median"]
                                                                                      + forward["median"])
                # against an echo in the actor's place that runs the same forward and nothing else of tf_node,
                # and that echo's own ratio against the placed sum (what the placed reading allows at best)
                entry["floor_forward_echo_roundtrip_ms"] = forward_echo
                entry["roundtrip_ratio_forward_echo"] = entry["roundtrip_ms"]["median"] / forward_echo["median"]
                entry["forward_echo_ratio_placed"] = forward_echo["median"] / (ping_placed["median"] + forward["median"])
                entry["bare_learner_updates_per_s"] = bare
                entry["learner_fraction"] = entry["learner_updates_per_s"] / bare if learners else None
                bar.update(1)
                return entry

            def repeat_key():
                key_repeats.append(measured([50] * 3, "process", 1, [f"key_repeat{len(key_repeats) + 1}"]))

            # the key configuration's repeats: evenly between the sweep's configurations, the last one at the end
            every = len(spec["configs"]) // repeats if repeats else 0
            for i, (hidden, mode, learners, sweeps, *variant) in enumerate(spec["configs"]):
                configs.append(measured(hidden, mode, learners, sweeps, *variant))
                if every and (i + 1) % every == 0 and len(key_repeats) < repeats - 1:
                    repeat_key()
            for m, n in spec["scaling"]:
                bar.set_postfix_str(f"scaling: {m} actor(s), {n} learner(s)")
                raw = closed([50] * 3, "process", n, actors=m)
                rows = [t[spec["warmup"]:spec["warmup"] + steps] for t in raw["timing"]]
                loops = np.concatenate([r[:, :4].sum(axis=1) for r in rows])
                rtts = np.concatenate([w["rtt"] for w in raw["worlds"]])
                scaling.append({"actors": m, "learners": n, "width": 50, "depth": 3, **_window_rates(raw),
                                "actor_loop_ms": floors.percentiles(loops), "roundtrip_ms": floors.percentiles(rtts)})
                bar.update(1)
            if repeats:
                repeat_key()
    finally:
        core.close()
    key = key_of({"configs": configs})
    result = {
        "benchmark": "tf_node actor loop (issue 6)",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                    "torch": __import__("torch").__version__, "load_average_at_start": _loadavg()},
        "settings": {"warmup_steps": spec["warmup"], "measured_steps": steps, "floor_steps": spec["floor_steps"],
                     "tiny": args.tiny, "base_config": os.path.relpath(BASE_CONFIG, PACKAGE_DIR)},
        "definitions": {"actor_loop_ms": "receive + compute + publish + save of one state (tf_node's timing log)",
                        "others": "end of one step to the receipt of the next (waiting for the world)",
                        "roundtrip_ms": "world node: state published -> action received",
                        "roundtrip_ratio": "round-trip median / (rospy floor median + forward floor median)",
                        "roundtrip_ratio_placed": "the same with the rospy floor placed as the loop's world node "
                                                  "and actor: both on actors.cpus, the world SCHED_BATCH, the echo "
                                                  "publishing synchronously from a thread at the actor's class",
                        "roundtrip_ratio_forward_echo": "round-trip median / the median of a placed echo that "
                                                        "answers with the same model's output (tensor, "
                                                        "forward_sample, list) and runs nothing else of tf_node",
                        "forward_echo_ratio_placed": "that forward echo's median / (placed rospy floor median + "
                                                     "forward floor median): the placed reading of a node with "
                                                     "no logic but the forward",
                        "world_nodes": "on actors.cpus, SCHED_BATCH (variant world_on_learner_core: on "
                                       "learners.cpus, normal class)",
                        "scheduling": "the class the actor's steps ran at: SCHED_FIFO at config/bench.yaml's "
                                      "actors.realtime_priority where the machine grants it (variant "
                                      "normal_class: the normal class), else why it was refused",
                        "long_steps": f"actor steps over {LONG_STEP_MS} ms; in the timing_detail variants also by "
                                      "what the step's thread did meanwhile (involuntary context switch: "
                                      "preempted; voluntary: waited)",
                        "learner_updates_per_s": "learner updates during the measured window (get_status)"},
        "thesis": THESIS, "targets": TARGETS,
        "key_config": {"width": 50, "depth": 3,
                       "checks": repeat_checks([key] + key_repeats),
                       "checks_of_each": [key_checks(e) for e in [key] + key_repeats],
                       "verdict": f"median over the sweep's measurement and {len(key_repeats)} repeats spread "
                                  f"over the run (actor loop max: the largest)",
                       "forward_echo_ratio_placed": float(np.median([e["forward_echo_ratio_placed"]
                                                                     for e in [key] + key_repeats])),
                       "roundtrip_ratio_vs_fastest_floor": fastest_floor_ratio([key] + key_repeats,
                                                                               configs + key_repeats)},
        "configs": configs, "scaling": scaling, "key_repeats": key_repeats,
        "wall_s": time.time() - started,
    }
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "actor_loop.json")
    with open(path + ".tmp", "w") as stream:
        json.dump(result, stream, indent=1)
    os.replace(path + ".tmp", path)
    if not args.no_plots:
        plot(result, out_dir)
    write_table(result, out_dir)
    shutil.rmtree(workdir, ignore_errors=True)
    print(f"wrote {path} in {result['wall_s']:.0f} s")
    for name, check in result["key_config"]["checks"].items():
        if name != "measurements":
            print(f"  3x50 {name}: {check[0]:.3f} {'met' if check[1] else 'NOT met'}")
    print(f"  ({result['key_config']['verdict']})")
    return 0


def _f(value: Optional[float], digits: int = 3) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def _long(config: Dict[str, Any]) -> str:
    long = config.get("long_steps") or {}
    if "count" not in long:
        return "–"
    return f"{long['count']:,} ({long['preempted']:,} / {long['waited']:,})" if "preempted" in long else f"{long['count']:,}"


def write_table(result: Dict[str, Any], out_dir: str) -> str:
    """``table.md``: every configuration's figures (the README's tables are copied from it)."""
    lines = ["| config | learner | params | loop median / p99 / max [ms] | receive / compute / publish / save "
             "median [ms] | round trip median / p99 [ms] | rospy floor / placed / forward echo [ms] | forward floor "
             "[ms] | ratio / placed / forward echo | learner upd/s | bare upd/s | steps > 1 ms (preempted / waited) |", "|" + "---|" * 12]
    for c in result["configs"] + result.get("key_repeats", []):
        loop, st, rt = c["actor_loop_ms"], c["stages_ms"], c["roundtrip_ms"]
        variant = c.get("variant", "default")
        learner = c["learner_mode"] + ("" if variant == "default" else ", " + ", ".join(variant.split("+")))
        repeat = [s for s in c["sweeps"] if s.startswith("key_repeat")]
        if repeat:
            learner += f" (repeat {repeat[0][len('key_repeat'):]})"
        lines.append(
            f"| {c['depth']}×{c['width']} | {learner} | {c['params']:,} | {_f(loop['median'])} / {_f(loop['p99'])} / "
            f"{_f(loop['max'], 2)} | {' / '.join(_f(st[s]['median']) for s in STAGES[:4])} | {_f(rt['median'])} / "
            f"{_f(rt['p99'], 2)} | {_f(c['floor_rospy_roundtrip_ms']['median'])} / "
            f"{_f(c.get('floor_rospy_placed_roundtrip_ms', {}).get('median'))} / "
            f"{_f(c.get('floor_forward_echo_roundtrip_ms', {}).get('median'))} | "
            f"{_f(c['floor_forward_ms']['median'])} | {_f(c['roundtrip_ratio'], 2)} / "
            f"{_f(c.get('roundtrip_ratio_placed'), 2)} / {_f(c.get('roundtrip_ratio_forward_echo'), 2)} | "
            f"{c['learner_updates_per_s']:,.0f} | {c['bare_learner_updates_per_s']:,.0f} | {_long(c)} |")
    checks = result.get("key_config", {}).get("checks", {})
    if "measurements" in checks:
        lines += ["", f"Key configuration (3×50, process learner), {result['key_config']['verdict']}, "
                      f"{checks['measurements']} measurements:", "",
                  "| check | value | target | |", "|---|---|---|---|"]
        for name, (value, ok) in ((k, v) for k, v in checks.items() if k != "measurements"):
            target = target_of(name, result["targets"])
            lines.append(f"| {name} | {_f(value, 3)} | {'≥' if name == 'learner_fraction' else '≤'} {target} | "
                         f"{'met' if ok else '**not met**'} |")
        schedules = sorted({c.get("scheduling", "") for c in [key_of(result)] + result.get("key_repeats", [])} - {""})
        if schedules:
            lines += ["", f"The key configuration's actor ran at: {'; '.join(schedules)}."]
        echo_placed = result["key_config"].get("forward_echo_ratio_placed")
        if echo_placed is not None:
            lines += ["", f"The forward echo (an echo in the actor's place that answers with the same model's output "
                          f"and runs nothing else of tf_node) has a placed ratio of {_f(echo_placed, 2)} itself "
                          f"(median over the key configuration's measurements; reported, not a check)."]
        fastest = result["key_config"].get("roundtrip_ratio_vs_fastest_floor")
        if fastest:
            lines += ["", f"Against the fastest rospy floor of the whole run ({_f(fastest['fastest_rospy_floor_ms'])} "
                          f"ms), the key configuration's round trip ({_f(fastest['roundtrip_median_ms'])} ms) gives a "
                          f"ratio of {_f(fastest['ratio'], 2)} (reported, not the check)."]
    lines += ["", "| actors m | learners n | actor steps/s (all) | learner updates/s (all) | loop median [ms] | "
              "round trip median [ms] |", "|---|---|---|---|---|---|"]
    for s in result["scaling"]:
        lines.append(f"| {s['actors']} | {s['learners']} | {s['actor_steps_per_s']:,.0f} | "
                     f"{s['learner_updates_per_s']:,.0f} | {_f(s['actor_loop_ms']['median'])} | "
                     f"{_f(s['roundtrip_ms']['median'])} |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out_dir, "table.md"), "w") as stream:
        stream.write(text)
    return text


def _loadavg() -> List[float]:
    try:
        return list(os.getloadavg())
    except OSError:
        return []


def plot(result: Dict[str, Any], out_dir: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"receive": "#4c72b0", "compute": "#dd8452", "publish": "#55a868", "save": "#c44e52",
              "others": "#cccccc"}
    for sweep, key, label, filename in (("width", "width", "hidden width (3 hidden layers)", "fig7_width.png"),
                                        ("depth", "depth", "hidden layers (width 50)", "fig8_depth.png")):
        rows = sorted((c for c in result["configs"] if sweep in c["sweeps"] and c.get("variant", "default") == "default"),
                      key=lambda c: c[key])
        rows = [c for i, c in enumerate(rows) if i == 0 or c[key] != rows[i - 1][key]]  # one bar per size
        if not rows:
            continue
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
        x = np.arange(len(rows))
        bottom = np.zeros(len(rows))
        for stage in STAGES:
            values = np.array([c["stages_ms"][stage]["median"] for c in rows])
            ax.bar(x, values, 0.6, bottom=bottom, label=stage, color=colors[stage])
            bottom += values
        ax.plot(x, [c["roundtrip_ms"]["median"] for c in rows], "k^", label="round trip (world)")
        ax.plot(x, [c["floor_rospy_roundtrip_ms"]["median"] + c["floor_forward_ms"]["median"] for c in rows],
                "kx", label="floor: rospy + forward")
        ax.plot(x, [c["floor_forward_echo_roundtrip_ms"]["median"] if "floor_forward_echo_roundtrip_ms" in c
                    else np.nan for c in rows], "k+", ms=9, label="floor: forward echo (placed)")
        ax.set_xticks(x, [str(c[key]) for c in rows])
        ax.set_xlabel(label)
        ax.set_ylabel("median per step [ms]")
        ax.set_title("actor loop stages (medians), 1 actor + 1 learner")
        # room above the bars for the legend, so that it covers none of them
        tops = [c["roundtrip_ms"]["median"] for c in rows] + list(bottom)
        ax.set_ylim(0, 1.45 * max(tops))
        ax.legend(fontsize=7, ncol=3, loc="upper left")
        ax2.plot(x, [c["actor_loop_ms"]["median"] for c in rows], "o-", label="actor loop median")
        ax2.plot(x, [c["actor_loop_ms"]["p99"] for c in rows], "s-", label="actor loop p99")
        ax2.plot(x, [c["actor_loop_ms"]["max"] for c in rows], "v-", label="actor loop max")
        ax2.plot(x, [c["floor_forward_ms"]["median"] for c in rows], "k--", label="bare forward median")
        ax2.axhline(THESIS["actor_loop_ms"]["mean"], color="gray", ls=":", label="thesis mean (TITAN GPU)")
        ax2.axhline(THESIS["actor_loop_ms"]["max"], color="gray", ls="-.", label="thesis max")
        ax2.set_yscale("log")
        ax2.set_xticks(x, [str(c[key]) for c in rows])
        ax2.set_xlabel(label)
        ax2.set_ylabel("ms")
        ax2.set_title("actor loop (receive+compute+publish+save)")
        ax2.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, filename), dpi=110)
        plt.close(fig)
    if result["scaling"]:
        fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in sorted({s["learners"] for s in result["scaling"]}):
            rows = sorted((s for s in result["scaling"] if s["learners"] == n), key=lambda s: s["actors"])
            ax.plot([s["actors"] for s in rows], [s["actor_steps_per_s"] for s in rows], "o-", label=f"n = {n}")
            ax2.plot([s["actors"] for s in rows], [s["learner_updates_per_s"] for s in rows], "o-", label=f"n = {n}")
        ax.set_xlabel("actors m (each with its own world node)")
        ax.set_ylabel("actor steps/s (all actors)")
        ax2.set_xlabel("actors m")
        ax2.set_ylabel("learner updates/s (all learners)")
        for a in (ax, ax2):
            a.legend()
            a.grid(alpha=0.3)
        fig.suptitle("scaling, 3x50 MLP, process learners, 2-core CPU")
        fig.tight_layout()
        fig.savefig(os.path.join(out_dir, "scaling.png"), dpi=110)
        plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())

"""The actor-loop benchmark (issue 6; thesis section 5, figures 7 and 8): ``make bench``.

On a private roscore (a free port, so runs stay isolated) it starts, per configuration, a tf_node
(config/bench.yaml, TFs transfer_functions/bench_loop.py) with m actors and n learners learning, and m
world-state nodes (:mod:`tf_node.bench.world_client`, own processes) that publish a state, wait for the
action and publish the next one. tf_node writes every actor step's stages (receive, compute, publish, save,
others) at shutdown; the world nodes write their round trips and read the learner updates from
``~get_status`` at the start and the end of the measured window. In the same run it measures the floors
(:mod:`tf_node.bench.floors`): bare rospy ping-pong (unpinned, and placed as the loop is), the same ping-pong
with an echo that runs the model's forward, bare forward, bare training step.

This module is the sweep and its command line: which configurations (:func:`plan`), each measured between
its floors, and the result file. One closed loop is :mod:`tf_node.bench.closed_loop`, the targets and the
key configuration's verdict :mod:`tf_node.bench.targets`, the table and the figures
:mod:`tf_node.bench.report`.

python -m tf_node.bench.run --out results/bench            # the full sweep (about 13 minutes here)
python -m tf_node.bench.run --out /tmp/bench --tiny        # a smoke run (make test)
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np
import yaml

from tf_node.bench import floors
from tf_node.bench.closed_loop import (BASE_CONFIG, LONG_STEP_MS, PACKAGE_DIR, run_closed_loop, summarize_config,
                                       variant_flags, window_rates)
from tf_node.bench.report import plot, write_table
from tf_node.bench.targets import TARGETS, THESIS, fastest_floor_ratio, key_checks, key_of, repeat_checks
from tf_node.ros.master import PrivateMaster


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
                scaling.append({"actors": m, "learners": n, "width": 50, "depth": 3, **window_rates(raw),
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


def _loadavg() -> List[float]:
    try:
        return list(os.getloadavg())
    except OSError:
        return []


if __name__ == "__main__":
    sys.exit(main())

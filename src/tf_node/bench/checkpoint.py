"""What a checkpoint costs the actor loop (issue #14: "a checkpoint save adds <= 1 ms to the actor loop max").

ROS-free: a :class:`~tf_node.system.System` with the in-process adapter, the benchmark's TFs (transfer_functions/
bench_loop.py), a 20 x 500 MLP (4.76 M parameters), one learner process learning, and a replay memory filled
to its 100,000 samples. A driver thread plays the world at ``--rate_hz``: each message is one actor step, in
the driver's thread, timed by the actor's own stage log (receive + compute + publish + save = the loop).

Each round measures a window without a checkpoint, then one automatic checkpoint (the writer process:
snapshot while the learners are held, pickling and disk in the writer), then, for comparison, one save by
the ``~save_checkpoint`` path (``System.save``: the same state serialised in the node's own process). Per
round the loop max inside each save is compared with the max of the window of the same length just before
it. Written: ``<out>/checkpoint_cost.json``.

python -m tf_node.bench.checkpoint --out results/reliability            # make checkpoint-bench (~2 min)
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import threading
import time
from typing import Any, Dict, List, Tuple

import numpy as np
import torch
from std_msgs.msg import Float32MultiArray

from tf_node.config import load_config
from tf_node.system import System
from tf_node.transfer.inprocess import InProcessAdapter


def make_system(workdir: str, hidden: List[int], capacity: int) -> System:
    config = load_config({
        "seed": 0,
        "model": {"input_shapes": [[3]], "output_shape": [3], "hidden": hidden, "threads": 1},
        "learners": {"count": 1, "mode": "process", "batch_size": 5, "publish_every": 10, "cpus": [1]},
        "replay": {"capacity": capacity, "min_size": 250},
        "actors": {"namespaces": [""], "cpus": [0], "timing_log_size": 400000,
                   "realtime_priority": 10},  # as make bench: SCHED_FIFO where granted, less noise from the others
        "transfer": {"files": ["bench_loop.py"], "watch": False},
        "checkpoint_path": os.path.join(workdir, "bench.pt"),
        "checkpoint_every_s": 1e9,  # the benchmark triggers each one itself
        "checkpoint_keep": 2,
    })
    system = System(config, InProcessAdapter(), log=lambda line: None)
    system.start()
    return system


def fill_replay(system: System, capacity: int, seed: int) -> None:
    """A full memory of random samples (what a long run leaves), in one load: the inserts would take minutes."""
    generator = torch.Generator().manual_seed(seed)
    state = {name: torch.rand((capacity, *shape), generator=generator) for name, shape in system.replay.fields}
    state["counters"] = torch.tensor([capacity, 0, 0, capacity, 0], dtype=torch.int64)
    system.replay.load_state_dict(state)


class Driver(threading.Thread):
    """The world: one Float32MultiArray state every 1/rate s; records each step's start time."""

    def __init__(self, system: System, rate_hz: float):
        super().__init__(name="bench-world", daemon=True)
        self.system = system
        self.period = 1.0 / rate_hz
        self.starts: List[float] = []
        self.stop = threading.Event()
        self.generator = np.random.default_rng(0)

    def run(self) -> None:
        next_time = time.perf_counter()
        step = 0
        while not self.stop.is_set():
            msg = Float32MultiArray(data=[float(v) for v in self.generator.uniform(-1, 1, 3)])
            msg.layout.data_offset = step
            self.starts.append(time.perf_counter())
            self.system.adapter.deliver("/bench/state", msg)
            step += 1
            next_time += self.period
            delay = next_time - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                next_time = time.perf_counter()


def loop_ms(system: System) -> np.ndarray:
    rows = system.actors[0].timing.rows()
    return rows[:, :4].sum(axis=1) * 1000.0  # receive + compute + publish + save


def window_max(starts: np.ndarray, loops: np.ndarray, begin: float, end: float) -> Tuple[float, int]:
    inside = (starts >= begin) & (starts < end)
    return (float(loops[inside].max()) if inside.any() else float("nan")), int(inside.sum())


def run(out: str, rounds: int, rate_hz: float, hidden: List[int], capacity: int, warmup_s: float) -> Dict[str, Any]:
    workdir = tempfile.mkdtemp(prefix="tf_node-ckpt-bench-")
    system = make_system(workdir, hidden, capacity)
    fill_replay(system, capacity, 0)
    driver = Driver(system, rate_hz)
    driver.start()
    time.sleep(warmup_s)
    began = time.perf_counter()
    system.checkpointer.checkpoint_once()  # starts the writer process (once per node, not per checkpoint)
    automatic_s = time.perf_counter() - began
    began = time.perf_counter()
    system.save(os.path.join(workdir, "manual.pt"))
    service_s = time.perf_counter() - began
    time.sleep(max(1.0, 1.2 * automatic_s))
    intervals: List[Dict[str, Any]] = []
    for _ in range(rounds):
        begin = time.perf_counter()
        system.checkpointer.checkpoint_once()
        end = time.perf_counter()
        automatic_s = end - begin
        intervals.append({"kind": "automatic", "begin": begin, "end": end,
                          "hold_ms": system.checkpointer.last_hold_s * 1000,
                          "write_s": system.checkpointer.last_seconds})
        time.sleep(max(1.0, 1.2 * service_s))  # a quiet window: the next save's baseline is the one before it
        begin = time.perf_counter()
        system.save(os.path.join(workdir, "manual.pt"))
        end = time.perf_counter()
        intervals.append({"kind": "service", "begin": begin, "end": end})
        service_s = end - begin
        time.sleep(max(1.0, 1.2 * automatic_s))
    driver.stop.set()
    driver.join()
    loops = loop_ms(system)
    starts = np.asarray(driver.starts[:len(loops)])
    loops = loops[:len(starts)]
    params = sum(p.numel() for p in system.model.parameters())
    size_mb = os.path.getsize(system.checkpointer.last_path) / 1e6
    for interval in intervals:
        length = interval["end"] - interval["begin"]
        interval["save_max_ms"], interval["save_steps"] = window_max(starts, loops, interval["begin"], interval["end"])
        interval["before_max_ms"], interval["before_steps"] = window_max(
            starts, loops, interval["begin"] - length, interval["begin"])
        interval["seconds"] = length
        interval["added_ms"] = interval["save_max_ms"] - interval["before_max_ms"]
    figures: Dict[str, Any] = {}
    for kind in ("automatic", "service"):
        chosen = [i for i in intervals if i["kind"] == kind]
        added = np.array([i["added_ms"] for i in chosen])
        figures[kind] = {
            "rounds": len(chosen),
            "seconds_median": float(np.median([i["seconds"] for i in chosen])),
            "loop_max_during_save_ms_median": float(np.nanmedian([i["save_max_ms"] for i in chosen])),
            "loop_max_before_save_ms_median": float(np.nanmedian([i["before_max_ms"] for i in chosen])),
            "added_to_loop_max_ms_median": float(np.nanmedian(added)),
            "added_to_loop_max_ms_worst": float(np.nanmax(added)),
        }
    figures["automatic"]["learners_held_ms_median"] = float(np.median([i["hold_ms"] for i in intervals
                                                                       if i["kind"] == "automatic"]))
    outside = np.ones(len(starts), dtype=bool)
    for interval in intervals:
        outside &= ~((starts >= interval["begin"]) & (starts < interval["end"]))
    summary = {
        "what": "actor loop (receive+compute+publish+save) max while a checkpoint is written vs the window of the "
                "same length before it; 20x500 MLP, one learner process learning, replay full",
        "command": f"python -m tf_node.bench.checkpoint --out {out} --rounds {rounds} --rate_hz {rate_hz}",
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "torch": torch.__version__,
                    "load_average": os.getloadavg()},
        "model": {"hidden": hidden, "parameters": params}, "replay_samples": capacity,
        "checkpoint_mb": round(size_mb, 1), "rate_hz": rate_hz, "steps": int(len(loops)),
        "loop_ms_outside_saves": {"median": float(np.median(loops[outside])),
                                  "p99": float(np.percentile(loops[outside], 99)),
                                  "max": float(loops[outside].max())},
        "target": "automatic: added_to_loop_max_ms_median <= 1.0",
        "met": bool(figures["automatic"]["added_to_loop_max_ms_median"] <= 1.0),
        **figures,
        "rounds": [{k: (round(v, 4) if isinstance(v, float) else v) for k, v in i.items()
                    if k not in ("begin", "end")} for i in intervals],
    }
    system.shutdown()
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "checkpoint_cost.json"), "w") as stream:
        json.dump(summary, stream, indent=2)
    for name in os.listdir(workdir):
        os.unlink(os.path.join(workdir, name))
    os.rmdir(workdir)
    return summary


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/reliability")
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--rate_hz", type=float, default=200.0)
    parser.add_argument("--hidden", default="500x20", help="WIDTHxDEPTH of the MLP")
    parser.add_argument("--capacity", type=int, default=100000)
    parser.add_argument("--warmup_s", type=float, default=3.0)
    args = parser.parse_args(argv)
    width, depth = (int(v) for v in args.hidden.split("x"))
    summary = run(args.out, args.rounds, args.rate_hz, [width] * depth, args.capacity, args.warmup_s)
    for kind in ("automatic", "service"):
        f = summary[kind]
        print(f"{kind:9s}: {f['seconds_median']:.2f} s per checkpoint; loop max {f['loop_max_before_save_ms_median']:.2f} ms "
              f"before, {f['loop_max_during_save_ms_median']:.2f} ms during (added: median "
              f"{f['added_to_loop_max_ms_median']:+.2f} ms, worst {f['added_to_loop_max_ms_worst']:+.2f} ms)")
    print(f"target (automatic adds <= 1 ms): {'met' if summary['met'] else 'NOT met'}; {summary['checkpoint_mb']} MB")


if __name__ == "__main__":
    main()

"""Benchmark of bags as data sets (``make bag-bench``): read speeds, both readers, the cache.

    python -m tf_node.bench.bags --out results/rosbag [--odometry 50000] [--images 3000] [--repeats 5]

Writes ``read.json`` (atomically) with, for each reader (Debian's rosbag Python API and the pure-Python
rosbags, measured in the same run):

* ``vdp_odometry``: nav_msgs/Odometry on /husky/odom through the VDP study's TFs (transfer_functions/
  vdp_husky.py), messages/s (target >= 20,000);
* ``reach_images``: 64x64 rgb8 sensor_msgs/Image, the joint states (``@latest``) and the planner's waypoint
  (transfer_functions/ur10_reach.py + ur10_reach_teacher.py), samples/s (target >= 1,000);
* the floors: the same bags iterated raw (no deserialization, no TF), and the conversion with the garbage
  collector left on;
* ``cache``: the same conversion through :func:`tf_node.data.bags.load_bags` twice, an empty cache and then
  its entry (target: the second >= 10x faster).

Each figure is the best of ``repeats`` runs (the machine is shared: the JSON also has the load average
before and after), with the median beside it. Not a test: nothing here fails on a slow machine; the
``meets`` entries say whether each target was met in this run.
"""
from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import tempfile
import time
from typing import Any, Callable, Dict, List

import genpy
import numpy as np

from tf_node.config import TRANSFER_DIR
from tf_node.data import bags
from tf_node.studies.vdp.evaluate import write_summary

JOINT_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
               "wrist_3_joint")
TARGETS = {"vdp_odometry_messages_per_s": 20000, "reach_images_samples_per_s": 1000, "cache_speedup": 10}


def write_odometry_bag(path: str, count: int, seed: int = 0) -> str:
    """The Husky's odometry as bullet_sim publishes it (50 Hz, frame odom), positions uniform in the VDP area."""
    import rosbag
    from nav_msgs.msg import Odometry
    points = np.random.default_rng(seed).uniform(-2.5, 2.5, size=(count, 2))
    with rosbag.Bag(path, "w") as bag:
        for i, (x, y) in enumerate(points):
            msg = Odometry()
            msg.header.seq = i
            msg.header.stamp = genpy.Time.from_sec(100.0 + 0.02 * i)
            msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
            msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
            msg.pose.pose.orientation.w = 1.0
            bag.write("/husky/odom", msg, t=msg.header.stamp)
    return path


def write_reach_bag(path: str, count: int, size: int = 64, seed: int = 0) -> str:
    """A camera at 10 Hz (rgb8, size x size), the joint states just before each image, and the planner's
    waypoint stamped like the image, as a recording of the planner-driven UR10 would hold them."""
    import rosbag
    from sensor_msgs.msg import Image, JointState
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
    rng = np.random.default_rng(seed)
    with rosbag.Bag(path, "w") as bag:
        for i in range(count):
            stamp = genpy.Time.from_sec(100.0 + 0.1 * i)
            joints = rng.uniform(-1.0, 1.0, size=6)
            state = JointState(name=list(JOINT_NAMES), position=[float(v) for v in joints])
            state.header.stamp = stamp
            bag.write("/arm/joint_states", state, t=stamp - genpy.Duration.from_sec(0.001))
            image = Image(height=size, width=size, encoding="rgb8", step=3 * size,
                          data=rng.integers(0, 256, size=3 * size * size, dtype=np.uint8).tobytes())
            image.header.stamp, image.header.frame_id = stamp, "camera"
            bag.write("/arm/camera/image_raw", image, t=stamp)
            waypoint = JointTrajectory(joint_names=list(JOINT_NAMES), points=[JointTrajectoryPoint(
                positions=[float(v) for v in joints + rng.uniform(-0.1, 0.1, size=6)])])
            waypoint.header.stamp = stamp
            bag.write("/arm/planner/waypoint", waypoint, t=stamp + genpy.Duration.from_sec(0.002))
    return path


def vdp_conversion() -> bags.Conversion:
    return bags.Conversion([os.path.join(TRANSFER_DIR, "vdp_husky.py")], ["husky"], [[2]], [2], {"mu": 1.0})


def reach_conversion(size: int = 64) -> bags.Conversion:
    files = [os.path.join(TRANSFER_DIR, name) for name in ("ur10_reach.py", "ur10_reach_teacher.py")]
    return bags.Conversion(files, ["arm"], [[3, size, size], [6]], [6],
                           {"image_size": size, "depth": False, "loop": "closed"})


def best_of(repeats: int, run: Callable[[], Any]) -> Dict[str, Any]:
    seconds: List[float] = []
    result = None
    for _ in range(repeats):
        started = time.perf_counter()
        result = run()
        seconds.append(time.perf_counter() - started)
    return {"best_s": min(seconds), "median_s": statistics.median(seconds), "runs_s": [round(s, 4) for s in seconds],
            "result": result}


def raw_floor(path: str, reader: str, repeats: int) -> Dict[str, Any]:
    """Messages/s of the reader alone: raw bytes in record order, nothing deserialized."""
    cls = bags.reader_class(reader)

    def run() -> int:
        bag = cls(path)
        try:
            topics = [c[0] for c in bag.connections()]
            return sum(1 for _ in bag.messages(topics))
        finally:
            bag.close()
    measured = best_of(repeats, run)
    return {"messages": measured["result"], "messages_per_s_best": measured["result"] / measured["best_s"],
            "messages_per_s_median": measured["result"] / measured["median_s"]}


def conversion_speed(path: str, conversion: bags.Conversion, reader: str, repeats: int, keep_gc: bool = False):
    def run():
        return bags.read_bags([path], conversion, reader=reader, keep_gc=keep_gc)[1]
    measured = best_of(repeats, run)
    report = measured["result"]
    return {"messages": report.messages, "samples": report.samples, "best_s": round(measured["best_s"], 4),
            "median_s": round(measured["median_s"], 4), "runs_s": measured["runs_s"],
            "messages_per_s_best": round(report.messages / measured["best_s"]),
            "messages_per_s_median": round(report.messages / measured["median_s"]),
            "samples_per_s_best": round(report.samples / measured["best_s"]),
            "samples_per_s_median": round(report.samples / measured["median_s"])}


def cache_speed(path: str, conversion: bags.Conversion, repeats: int) -> Dict[str, Any]:
    """First run into an empty cache, then the run that finds the entry; best of ``repeats`` pairs. Each is
    timed until the offline stage has its tensors (``dataset_tensors``, which reads every value to check it
    is finite): the cache's memory maps are not counted as read before they are."""
    from tf_node.core.learner import dataset_tensors

    def tensors():
        arrays, report = bags.load_bags(path, conversion, cache_dir=folder)
        dataset_tensors(arrays, conversion.input_shapes, conversion.output_shape, path)
        return report
    firsts, seconds = [], []
    for _ in range(repeats):
        folder = tempfile.mkdtemp(prefix="tf_node_bag_cache_")
        try:
            started = time.perf_counter()
            first = tensors()
            firsts.append(time.perf_counter() - started)
            started = time.perf_counter()
            second = tensors()
            seconds.append(time.perf_counter() - started)
            assert not first.cached and second.cached, "the second load did not come from the cache"
        finally:
            shutil.rmtree(folder, ignore_errors=True)
    return {"first_s_best": round(min(firsts), 4), "second_s_best": round(min(seconds), 5),
            "first_s_median": round(statistics.median(firsts), 4), "second_s_median": round(statistics.median(seconds), 5),
            "speedup_best": round(min(firsts) / min(seconds), 1),
            "speedup_median": round(statistics.median(firsts) / statistics.median(seconds), 1)}


def run(out: str, odometry: int, images: int, repeats: int) -> Dict[str, Any]:
    started = time.monotonic()
    load_before = os.getloadavg()
    folder = tempfile.mkdtemp(prefix="tf_node_bag_bench_")
    try:
        print(f"writing bags: {odometry} odometry messages, {images} image samples", flush=True)
        odometry_bag = write_odometry_bag(os.path.join(folder, "vdp_odometry.bag"), odometry)
        reach_bag = write_reach_bag(os.path.join(folder, "reach_images.bag"), images)
        results: Dict[str, Any] = {"readers": {}}
        for reader in ("rosbag", "rosbags"):
            print(f"reader {reader}", flush=True)
            results["readers"][reader] = {
                "vdp_odometry": conversion_speed(odometry_bag, vdp_conversion(), reader, repeats),
                "vdp_odometry_gc_on": conversion_speed(odometry_bag, vdp_conversion(), reader, repeats, keep_gc=True),
                "vdp_odometry_raw_floor": raw_floor(odometry_bag, reader, repeats),
                "reach_images": conversion_speed(reach_bag, reach_conversion(), reader, repeats),
                "reach_images_raw_floor": raw_floor(reach_bag, reader, repeats),
            }
        chosen = bags.reader_class("auto").name
        print(f"cache (reader {chosen})", flush=True)
        results["cache"] = {"reader": chosen,
                            "vdp_odometry": cache_speed(odometry_bag, vdp_conversion(), repeats),
                            "reach_images": cache_speed(reach_bag, reach_conversion(), repeats)}
        readers = results["readers"]
        figures = {
            "vdp_odometry_messages_per_s": readers[chosen]["vdp_odometry"]["messages_per_s_best"],
            "reach_images_samples_per_s": readers[chosen]["reach_images"]["samples_per_s_best"],
            "cache_speedup": min(results["cache"]["vdp_odometry"]["speedup_best"],
                                 results["cache"]["reach_images"]["speedup_best"]),
        }
        data = {
            "what": "bags through the node's TFs (tf_node.bench.bags); best of repeats, medians beside",
            "auto_reader": chosen,
            "figures": figures,
            "targets": TARGETS,
            "meets": {key: figures[key] >= TARGETS[key] for key in TARGETS},
            "sizes": {"odometry_messages": odometry, "image_samples": images, "image_size": 64, "repeats": repeats},
            **results,
            "machine": {"cpus": os.cpu_count(), "load_average_before": [round(v, 2) for v in load_before],
                        "load_average_after": [round(v, 2) for v in os.getloadavg()],
                        "python": platform.python_version()},
            "wall_seconds": round(time.monotonic() - started, 1),
        }
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    write_summary(os.path.join(out, "read.json"), data)
    return data


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/rosbag")
    parser.add_argument("--odometry", type=int, default=50000, help="odometry messages in the VDP bag")
    parser.add_argument("--images", type=int, default=3000, help="image samples in the reaching bag")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    data = run(args.out, args.odometry, args.images, args.repeats)
    for reader, figures in data["readers"].items():
        print(f"{reader:>8}: VDP odometry {figures['vdp_odometry']['messages_per_s_best']:,} msg/s "
              f"(raw floor {figures['vdp_odometry_raw_floor']['messages_per_s_best']:,.0f}), reaching images "
              f"{figures['reach_images']['samples_per_s_best']:,} samples/s")
    print(f"cache speed-up: {data['figures']['cache_speedup']}x; meets {data['meets']}; "
          f"{os.path.join(args.out, 'read.json')}")


if __name__ == "__main__":
    main()

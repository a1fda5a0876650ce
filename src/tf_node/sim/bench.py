"""What the generic bullet world costs: steps per second of each world, each sensor's share of a control
period, and the generic Husky and UR10 against the thesis's own world classes, measured in one run. ROS-free.

    tools/run.sh python -m tf_node.sim.bench --out results/sim        # make sim-bench: bench.json, bench.png

Fast lockstep is the world advancing as soon as its controller answers, so its rate is what the world's loop
turn costs: the commands taken, ``control_period_steps`` physics steps with every controller updating before
each, then every due output (joint states, odometry, sensor readings) built. That is measured here in-process,
``advance()`` + ``outputs()``, without the node's rospy publishing (which is the same for every world).

The generic and the class-based world of one robot alternate in rounds within one run, the generic one timed
right before its class, so that a drift of this shared machine's speed falls on both. Each world's figures are
the median and the fastest of its rounds; the ratio generic / class is taken of the fastest rounds (the least
disturbed, timeit's rule), and the median of the paired per-round ratios is written beside it.

Targets (issue #26): the generic worlds no slower than today's classes (seconds per period ratio <= 1.1); a
360-ray laser at 10 Hz costs <= 10 % of a control period.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional, Sequence

import yaml

from .description import load_description
from .robot_world import RobotWorld
from .scene import PACKAGE_DIR, RobotSpec, RobotWorldConfig, WorldFile, load_world_file
from .trajectory import TrajectoryCommand, TrajectoryPoint
from .world import URDF_DIR

CONFIG = os.path.join(PACKAGE_DIR, "config")
UR10_JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
               "wrist_3_joint"]
UR10_HOME = [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]
TARGET_RATIO = 1.1
TARGET_LASER_SHARE = 0.10


def _yaml(*parts: str) -> dict:
    with open(os.path.join(CONFIG, *parts)) as f:
        return yaml.safe_load(f) or {}


@dataclass
class WorldCase:
    """One world to time: how to build it, and what to command every period (a moving robot costs more)."""

    name: str
    build: Callable[[], object]
    drive: Callable[[object, int], None]


def _generic(scene: WorldFile, spec: RobotSpec, description: str, controllers: dict,
             sensors: bool = False) -> RobotWorld:
    """A world in fast lockstep; without its world file's sensors unless ``sensors`` (they are costed apart)."""
    if not sensors:
        scene.sensors = []
    world = RobotWorld(RobotWorldConfig(scene=scene, mode="lockstep", fast=True))
    world.add_robot(spec, load_description(description), controllers)
    return world


def generic_husky(laser: bool = False) -> RobotWorld:
    parameters = dict(_yaml("robots", "husky_controllers.yaml"))
    scene = load_world_file(os.path.join(CONFIG, "worlds", "husky_obstacles.yaml" if laser else "empty.yaml"))
    if laser:
        parameters["sensors"] = _yaml("robots", "husky_sensors.yaml")["sensors"]
    return _generic(scene, RobotSpec("/husky", "husky", spawn=["joint_state_controller", "husky_velocity_controller"],
                                     position=[0.0, 0.0, 0.02]), "husky/husky.urdf", parameters, sensors=laser)


def generic_ur10(sensors: bool = False) -> RobotWorld:
    scene = load_world_file(os.path.join(CONFIG, "worlds", "ur10_table.yaml"))
    spec = RobotSpec("/ur10", "ur10", spawn=["joint_state_controller", "arm_controller"], fixed_base=True,
                     joint_positions=dict(zip(UR10_JOINTS, UR10_HOME)))
    return _generic(scene, spec, os.path.join(URDF_DIR, "ur10.urdf"), _yaml("robots", "ur10_controllers.yaml"),
                    sensors)


def generic_panda(sensors: bool = False) -> RobotWorld:
    return _generic(load_world_file(os.path.join(CONFIG, "worlds", "panda_table.yaml")),
                    RobotSpec("/panda", "panda", spawn=["joint_state_controller", "arm_controller", "hand_controller"],
                              fixed_base=True), "franka_panda/panda.urdf", _yaml("robots", "panda_controllers.yaml"),
                    sensors)


def generic_iiwa() -> RobotWorld:
    return _generic(load_world_file(os.path.join(CONFIG, "worlds", "iiwa.yaml")),
                    RobotSpec("/iiwa", "iiwa", spawn=["joint_state_controller", "arm_controller"], fixed_base=True),
                    "kuka_iiwa/model.urdf", _yaml("robots", "iiwa_controllers.yaml"))


def class_husky():
    from .config import WorldConfig
    from .husky import HuskyWorld
    return HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True))


def class_ur10():
    from .config import WorldConfig
    from .ur10 import Ur10World
    config = WorldConfig(world="ur10", mode="lockstep", fast=True)
    config.ur10.camera.rate = 0.0  # the camera is costed apart, as the generic world's
    return Ur10World(config)


def _twist(world, period: int) -> None:
    """A Twist that changes every second (the controllers' command path is part of the cost)."""
    from .controllers import TwistCommand
    linear, angular = (0.5, 0.5) if (period // 50) % 2 == 0 else (0.3, -0.8)
    if isinstance(world, RobotWorld):
        world.command("husky", "husky_velocity_controller", "cmd_vel", TwistCommand((linear, 0, 0), (0, 0, angular)))
    else:
        world.apply_twist(linear, angular)


def _arm_trajectory(joints: Sequence[str], home: Sequence[float], model: str, controller: str = "arm_controller"):
    def drive(world, period: int) -> None:
        if period % 50:
            return  # a new 1 s trajectory every second, as a learning controller sends them
        sign = 1.0 if (period // 50) % 2 == 0 else -1.0
        goal = [q + sign * 0.2 for q in home]
        command = TrajectoryCommand(list(joints), [TrajectoryPoint(goal, [0.0] * len(goal), time_from_start=1.0)])
        if isinstance(world, RobotWorld):
            world.command(model, controller, "command", command)
        else:
            world.execute_trajectory(command)
    return drive


def _observe(world) -> None:
    """What the node builds for publishing each period: generic outputs, or the classes' state reads."""
    if isinstance(world, RobotWorld):
        world.outputs()
        return
    world.joint_states()
    if hasattr(world, "odometry"):
        world.odometry()
    else:
        world.link_poses()


def time_world(case: WorldCase, periods: int) -> float:
    """Seconds per control period (advance + outputs) over ``periods``, after a warm-up second."""
    world = case.build()
    try:
        for period in range(50):
            case.drive(world, period)
            world.advance()
            _observe(world)
        start = time.perf_counter()
        for period in range(periods):
            case.drive(world, period)
            world.advance()
            _observe(world)
        return (time.perf_counter() - start) / periods
    finally:
        world.close()


def sensor_costs(rounds: int) -> Dict[str, dict]:
    """Each sensor of the Husky-with-laser and Panda worlds: ms per reading, and its share of a control period
    at its configured rate (readings per period x ms per reading / period)."""
    found: Dict[str, List[float]] = {}
    meta: Dict[str, dict] = {}
    for build in (lambda: generic_husky(laser=True), lambda: generic_panda(True), lambda: generic_ur10(True)):
        world = build()
        try:
            world.advance()
            period = world.config.control_period
            for entry in world._sensors:
                sensor = entry.sensor
                if sensor is None:
                    continue
                for _ in range(rounds):
                    start = time.perf_counter()
                    sensor.sample(world.sim_time)
                    found.setdefault(entry.config["name"], []).append(time.perf_counter() - start)
                meta[entry.config["name"]] = {"type": entry.config["type"], "rate_hz": sensor.rate,
                                              "control_period_s": period,
                                              "samples": entry.config.get("samples"),
                                              "image": entry.config.get("image")}
        finally:
            world.close()
    results = {}
    for name, times in found.items():
        ms = statistics.median(times) * 1e3
        m = meta[name]
        # readings per period (rate x period) x seconds per reading, over the period: rate x seconds per reading
        share = m["rate_hz"] * ms * 1e-3 if m["rate_hz"] else None
        results[name] = dict(m, ms_per_reading=round(ms, 4), share_of_control_period=share)
    return results


def run(out_dir: str, rounds: int = 9, periods: int = 150, plots: bool = True) -> dict:
    from tqdm import tqdm
    worlds = {
        "husky (generic)": WorldCase("husky (generic)", generic_husky, _twist),
        "husky (HuskyWorld)": WorldCase("husky (HuskyWorld)", class_husky, _twist),
        "ur10 (generic)": WorldCase("ur10 (generic)", generic_ur10, _arm_trajectory(UR10_JOINTS, UR10_HOME, "ur10")),
        "ur10 (Ur10World)": WorldCase("ur10 (Ur10World)", class_ur10, _arm_trajectory(UR10_JOINTS, UR10_HOME, "ur10")),
        "panda": WorldCase("panda", generic_panda,
                           _arm_trajectory([f"panda_joint{i}" for i in range(1, 8)],
                                           [0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.8], "panda")),
        "iiwa (1 ms step)": WorldCase("iiwa (1 ms step)", generic_iiwa,
                                      _arm_trajectory([f"lbr_iiwa_joint_{i}" for i in range(1, 8)], [0.1] * 7, "iiwa")),
        "husky with laser, IMU, bumper": WorldCase("husky with laser, IMU, bumper", lambda: generic_husky(True), _twist),
    }
    seconds: Dict[str, List[float]] = {name: [] for name in worlds}
    with tqdm(total=rounds * len(worlds), desc="sim-bench", unit="world") as bar:
        for _ in range(rounds):  # alternate: every world once per round
            for name, case in worlds.items():
                seconds[name].append(time_world(case, periods))
                bar.update()
    figures = {}
    for name, values in seconds.items():
        per_period = statistics.median(values)
        world = worlds[name].build()
        steps = world.config.control_period_steps
        period = world.config.control_period
        world.close()
        best = min(values)
        figures[name] = {"ms_per_control_period": round(per_period * 1e3, 4),
                         "ms_per_control_period_fastest_round": round(best * 1e3, 4),
                         "control_periods_per_s": round(1.0 / per_period, 1),
                         "physics_steps_per_s": round(steps / per_period, 1),
                         "real_time_factor": round(period / per_period, 2),
                         "real_time_factor_fastest_round": round(period / best, 2),
                         "rounds_ms": [round(v * 1e3, 4) for v in values]}
    # This machine is shared: a round's time can grow several-fold under others' load. Each generic world is
    # timed right before its class in every round, so the paired ratios of one round share their load; the
    # fastest round of each is the least disturbed (timeit's rule). The target is judged on the latter.
    pairs = (("husky", "HuskyWorld"), ("ur10", "Ur10World"))
    paired = {robot: [g / c for g, c in zip(seconds[f"{robot} (generic)"], seconds[f"{robot} ({cls})"])]
              for robot, cls in pairs}
    ratios = {robot: min(seconds[f"{robot} (generic)"]) / min(seconds[f"{robot} ({cls})"]) for robot, cls in pairs}
    sensors = sensor_costs(rounds=20)
    laser_share = sensors["front_laser"]["share_of_control_period"]
    summary = {
        "command": "make sim-bench (tools/run.sh python -m tf_node.sim.bench --out results/sim)",
        "what": "in-process advance() + outputs() per control period in fast lockstep, median of alternating rounds",
        "rounds": rounds, "periods_per_round": periods,
        "worlds": figures,
        "generic_over_class_ratio": {k: round(v, 3) for k, v in ratios.items()},
        "generic_over_class_ratio_how": "fastest round of the generic world / fastest round of the class",
        "generic_over_class_paired_ratio_median": {k: round(statistics.median(v), 3) for k, v in paired.items()},
        "generic_over_class_paired_ratios": {k: [round(x, 3) for x in v] for k, v in paired.items()},
        "sensors": sensors,
        "targets": {"generic_over_class_ratio_max": TARGET_RATIO, "laser_360_10hz_share_max": TARGET_LASER_SHARE,
                    "met": {"husky_ratio": ratios["husky"] <= TARGET_RATIO, "ur10_ratio": ratios["ur10"] <= TARGET_RATIO,
                            "laser_share": laser_share <= TARGET_LASER_SHARE}},
    }
    os.makedirs(out_dir, exist_ok=True)
    tmp = os.path.join(out_dir, "bench.json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
    os.replace(tmp, os.path.join(out_dir, "bench.json"))
    if plots:
        plot(summary, os.path.join(out_dir, "bench.png"))
    return summary


def plot(summary: dict, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2))
    names = list(summary["worlds"])
    values = [summary["worlds"][n]["real_time_factor_fastest_round"] for n in names]
    colours = ["tab:blue" if "generic" in n or "(" not in n or "step" in n or "laser" in n else "tab:gray"
               for n in names]
    left.barh(names, values, color=colours)
    left.set_xlabel("real-time factor in fast lockstep, fastest round (sim s per wall s)")
    left.set_title("worlds: advance + outputs per control period")
    left.invert_yaxis()
    for y, v in enumerate(values):
        left.text(v, y, f" {v:.0f}x", va="center")
    sensors = summary["sensors"]
    labels = [f"{n} ({s['type']}, {s['rate_hz']:.0f} Hz)" for n, s in sensors.items()]
    shares = [100 * (s["share_of_control_period"] or 0) for s in sensors.values()]
    right.barh(labels, shares, color="tab:green")
    right.axvline(100 * TARGET_LASER_SHARE, color="tab:red", linestyle="--", label="10 % (the laser's target)")
    right.set_xlabel("% of a 20 ms control period")
    right.set_title("sensors: cost per control period at their rate")
    right.invert_yaxis()
    right.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/sim")
    parser.add_argument("--rounds", type=int, default=9)
    parser.add_argument("--periods", type=int, default=150, help="control periods per world per round")
    parser.add_argument("--no-plots", action="store_true")
    args = parser.parse_args(argv)
    summary = run(args.out, args.rounds, args.periods, not args.no_plots)
    print(json.dumps({"worlds": {k: v["real_time_factor_fastest_round"] for k, v in summary["worlds"].items()},
                      "generic_over_class_ratio": summary["generic_over_class_ratio"],
                      "paired_ratio_median": summary["generic_over_class_paired_ratio_median"],
                      "laser_share": summary["sensors"]["front_laser"]["share_of_control_period"],
                      "met": summary["targets"]["met"]}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

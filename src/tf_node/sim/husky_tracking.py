"""How well the bullet Husky follows cmd_vel: steady-state tracking over a grid of Twists, and its odometry.

ROS-free; drives a HuskyWorld the way bullet_sim does (``apply_twist``, then one ``advance`` per control
period), so what it measures is what a ROS user's controller gets::

    tools/run.sh python -m tf_node.sim.husky_tracking --out results/husky       # tracking.{json,md,png}
    tools/run.sh python -m tf_node.sim.husky_tracking --world class --calibrate # fit the two multipliers

By default it measures the Husky as husky_world.launch and the studies run it: configurations of the generic
world, :data:`GENERIC_FILES` (the thesis's controllers, the URDF corrections, the ground-truth p3d), driven
through :class:`tf_node.sim.wheeled.WheeledRobot`, its odometry the p3d's. ``--world class`` measures the
HuskyWorld class it replaced (the multipliers were calibrated on it, with the same physics).

For each command the Husky starts at rest at the origin, holds the Twist for ``hold_s`` of sim time and is
measured over the last ``window_s``, from its ``base_link`` poses at the control-period boundaries:

* **yaw rate**: the unwrapped change of yaw over the window / the window;
* **speed**: the norm of the mean planar velocity of base_link in its own frame (forward and lateral, each
  period's displacement turned into the frame halfway through that period); for an in-place turn this is the
  drift;
* **odometry error**: for every period in the window, ``odometry()``'s twist (linear x, y; angular z) against the
  mean over that period measured from the two poses, as ``|difference| / max(|measured|, floor)``.

A measurement is within tolerance when ``|measured - commanded| <= max(rel_tol * |commanded|, abs_tol)``: 10 %
of the command, and at least ``abs_tol`` (0.02 m/s, 0.02 rad/s), the bound on an in-place turn's drift and
what a zero command allows.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .config import WorldConfig
from .husky import HuskyWorld
from .scene import PACKAGE_DIR
from .thesis_husky import FILES as GENERIC_FILES
from .thesis_husky import thesis_husky

LINEAR_GRID = (-1.0, -0.5, 0.0, 0.5, 1.0)
"""Commanded linear.x values of the grid, m/s (the Husky's limit is 1 m/s)."""
ANGULAR_GRID = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
"""Commanded angular.z values of the grid, rad/s."""
REL_TOL = 0.10
"""Yaw rate and speed within 10 % of the command."""
ABS_TOL = 0.02
"""... and at least this much (m/s, rad/s): an in-place turn's drift bound, and what a zero command allows."""
ODOMETRY_TOL = 0.05
"""The odometry's twist within 5 % of the mean measured over the last control period."""
ODOMETRY_FLOOR = 0.01
"""m/s or rad/s: relative odometry errors are taken against at least this, so that a component at rest (the
lateral velocity on a straight line) is not divided by nearly zero."""


@dataclasses.dataclass
class TrackingPoint:
    """One command held to steady state and what the Husky did."""

    linear_cmd: float
    """Commanded linear.x, m/s."""
    angular_cmd: float
    """Commanded angular.z, rad/s."""
    yaw_rate: float
    """Measured mean yaw rate over the window, rad/s."""
    forward: float
    """Mean velocity of base_link along its own x over the window, m/s."""
    lateral: float
    """Mean velocity of base_link along its own y over the window, m/s (sideways slip)."""
    odometry_error: float
    """Largest relative error of the odometry's twist against the measured per-period mean, over the window."""
    instant_error: float
    """The same for the velocity at the instant of each period's end (what odometry reported before issue #18),
    for comparison."""

    @property
    def speed(self) -> float:
        """Norm of the mean planar velocity, m/s (the drift of an in-place turn)."""
        return math.hypot(self.forward, self.lateral)

    @property
    def yaw_error(self) -> float:
        """|yaw rate - command|, rad/s."""
        return abs(self.yaw_rate - self.angular_cmd)

    @property
    def speed_error(self) -> float:
        """|speed - |linear command||, m/s."""
        return abs(self.speed - abs(self.linear_cmd))

    def yaw_ok(self, rel_tol: float = REL_TOL, abs_tol: float = ABS_TOL) -> bool:
        """Yaw rate within tolerance of the command."""
        return self.yaw_error <= tolerance(self.angular_cmd, rel_tol, abs_tol)

    def speed_ok(self, rel_tol: float = REL_TOL, abs_tol: float = ABS_TOL) -> bool:
        """Speed within tolerance of the command."""
        return self.speed_error <= tolerance(self.linear_cmd, rel_tol, abs_tol)

    def to_dict(self) -> Dict[str, float]:
        """Plain dict with the derived errors and verdicts (for tracking.json)."""
        row = dataclasses.asdict(self)
        row.update(speed=self.speed, yaw_error=self.yaw_error, speed_error=self.speed_error,
                   yaw_ok=self.yaw_ok(), speed_ok=self.speed_ok())
        return row


def tolerance(command: float, rel_tol: float = REL_TOL, abs_tol: float = ABS_TOL) -> float:
    """Allowed |measured - commanded| for a command: ``max(rel_tol * |command|, abs_tol)``."""
    return max(rel_tol * abs(command), abs_tol)


def _planar(pose: Tuple[float, float, float]) -> np.ndarray:
    return np.array(pose, dtype=float)


def _period_mean(before: np.ndarray, after: np.ndarray, seconds: float) -> Tuple[float, float, float]:
    """Mean (forward, lateral, yaw rate) between two planar poses (x, y, unwrapped yaw), in the heading halfway."""
    dx, dy = (after[:2] - before[:2]) / seconds
    heading = 0.5 * (before[2] + after[2])
    return (dx * math.cos(heading) + dy * math.sin(heading), -dx * math.sin(heading) + dy * math.cos(heading),
            (after[2] - before[2]) / seconds)


def _relative_error(reported: Sequence[float], measured: Sequence[float]) -> float:
    return max(abs(r - m) / max(abs(m), ODOMETRY_FLOOR) for r, m in zip(reported, measured))


def measure(world, linear: float, angular: float, hold_s: float = 3.0,
            window_s: float = 1.5) -> TrackingPoint:
    """Reset ``world``, hold the Twist (linear, angular) for ``hold_s`` sim seconds, one ``advance`` per control
    period, and measure over the last ``window_s`` (see the module docstring). ``world`` is a HuskyWorld or a
    :class:`WheeledRobot`: both have reset, apply_twist, advance, base_pose and odometry."""
    period = world.config.control_period
    periods, window = int(round(hold_s / period)), int(round(window_s / period))
    if not 0 < window <= periods:
        raise ValueError(f"window_s {window_s} must be positive and at most hold_s {hold_s}")
    world.reset()
    world.apply_twist(linear, angular)
    for _ in range(periods - window):
        world.advance()
    poses = [_planar(world.base_pose())]
    odometry_error = instant_error = 0.0
    for _ in range(window):
        world.advance()
        pose = _planar(world.base_pose())
        pose[2] = poses[-1][2] + math.remainder(pose[2] - poses[-1][2], 2.0 * math.pi)  # unwrap
        forward, lateral, yaw_rate = _period_mean(poses[-1], pose, period)
        odom = world.odometry()
        odometry_error = max(odometry_error, _relative_error(
            (odom.linear[0], odom.linear[1], odom.angular[2]), (forward, lateral, yaw_rate)))
        instant_error = max(instant_error, _relative_error(_instant_twist(world), (forward, lateral, yaw_rate)))
        poses.append(pose)
    track = np.array(poses)
    means = [_period_mean(a, b, period) for a, b in zip(track[:-1], track[1:])]
    forward = float(np.mean([m[0] for m in means]))
    lateral = float(np.mean([m[1] for m in means]))
    yaw_rate = float((track[-1, 2] - track[0, 2]) / (window * period))
    return TrackingPoint(float(linear), float(angular), yaw_rate, forward, lateral, odometry_error, instant_error)


def _instant_twist(world) -> Tuple[float, float, float]:
    """(forward, lateral, yaw rate) of the base at this instant: the odometry before issue #18."""
    if hasattr(world, "instant_twist"):
        return world.instant_twist()
    client = world.client
    linear, angular = client.getBaseVelocity(world.robot)
    rotation = np.array(client.getMatrixFromQuaternion(world.base_link_pose()[1])).reshape(3, 3)
    body_linear, body_angular = rotation.T @ np.array(linear), rotation.T @ np.array(angular)
    return float(body_linear[0]), float(body_linear[1]), float(body_angular[2])


def sweep(config: Optional[WorldConfig] = None, linear_grid: Sequence[float] = LINEAR_GRID,
          angular_grid: Sequence[float] = ANGULAR_GRID, hold_s: float = 3.0,
          window_s: float = 1.5) -> List[TrackingPoint]:
    """:func:`measure` every (linear, angular) of the grid in one world (reset before each)."""
    world = HuskyWorld(config or WorldConfig(world="husky")) if config != "generic" else thesis_husky()
    try:
        return [measure(world, v, w, hold_s, window_s) for v in linear_grid for w in angular_grid]
    finally:
        world.close()


def summary(points: Sequence[TrackingPoint], rel_tol: float = REL_TOL, abs_tol: float = ABS_TOL) -> Dict:
    """The figures a reader wants: worst errors (absolute and as a fraction of the tolerance), in-place drift,
    odometry error, how many points pass."""
    def worst(key, value, among=points):
        if not among:
            return None
        point = max(among, key=value)
        return {"value": value(point), "command": [point.linear_cmd, point.angular_cmd], key: getattr(point, key)}

    in_place = [p for p in points if p.linear_cmd == 0.0 and p.angular_cmd != 0.0]
    turning = [p for p in points if p.angular_cmd != 0.0]
    driving = [p for p in points if p.linear_cmd != 0.0]
    return {
        "points": len(points),
        "passing": sum(p.yaw_ok(rel_tol, abs_tol) and p.speed_ok(rel_tol, abs_tol) for p in points),
        "worst_yaw_error_fraction_of_tolerance": worst(
            "yaw_rate", lambda p: p.yaw_error / tolerance(p.angular_cmd, rel_tol, abs_tol)),
        "worst_speed_error_fraction_of_tolerance": worst(
            "speed", lambda p: p.speed_error / tolerance(p.linear_cmd, rel_tol, abs_tol)),
        "worst_relative_yaw_error": worst("yaw_rate", lambda p: p.yaw_error / abs(p.angular_cmd), turning),
        "worst_relative_speed_error": worst("speed", lambda p: p.speed_error / abs(p.linear_cmd), driving),
        "max_in_place_drift_m_s": max((p.speed for p in in_place), default=None),
        "max_odometry_error": max(p.odometry_error for p in points),
        "max_instant_velocity_error": max(p.instant_error for p in points),
        "rel_tol": rel_tol, "abs_tol": abs_tol, "odometry_tol": ODOMETRY_TOL,
    }


def calibrate(config: Optional[WorldConfig] = None, iterations: int = 3, hold_s: float = 3.0,
              window_s: float = 1.5) -> Tuple[float, float, List[Dict[str, float]]]:
    """Fit ``wheel_radius_multiplier`` and ``wheel_separation_multiplier`` to measurement.

    Each iteration drives straight at 0.5 and 1 m/s and turns in place at 0.5, 1 and 1.5 rad/s with the current
    values. Speed goes as 1 / radius multiplier and an in-place turn's yaw rate as separation multiplier / the
    true effective track, so each is scaled by the least-squares gain measured / commanded (radius first, as
    it also scales the turn). Returns the two multipliers and each iteration's gains."""
    config = config or WorldConfig(world="husky")
    config.validate()
    history = []
    for _ in range(iterations):
        straight = sweep(config, (0.5, 1.0), (0.0,), hold_s, window_s)
        speed_gain = (sum(p.forward * p.linear_cmd for p in straight)
                      / sum(p.linear_cmd ** 2 for p in straight))
        config.husky.wheel_radius_multiplier *= speed_gain
        turns = sweep(config, (0.0,), (0.5, 1.0, 1.5), hold_s, window_s)
        yaw_gain = sum(p.yaw_rate * p.angular_cmd for p in turns) / sum(p.angular_cmd ** 2 for p in turns)
        config.husky.wheel_separation_multiplier /= yaw_gain
        history.append({"speed_gain": speed_gain, "yaw_gain": yaw_gain,
                        "wheel_radius_multiplier": config.husky.wheel_radius_multiplier,
                        "wheel_separation_multiplier": config.husky.wheel_separation_multiplier})
    return config.husky.wheel_radius_multiplier, config.husky.wheel_separation_multiplier, history


# ------------------------------------------------------------------------------------------------ reports
def _parameters(config) -> str:
    """The parameters line of tracking.md: the class's ``husky.*`` or the generic world's files."""
    if config == "generic":
        names = ", ".join(f"`config/robots/{os.path.basename(p)}`" for p in GENERIC_FILES)
        return (f"Configuration of the generic world (no Husky class): {names} on pybullet_data's husky.urdf, "
                "driven through husky_velocity_controller/cmd_vel, odometry from the p3d ground truth.")
    h = config.husky
    return (f"Parameters (`husky.*`): wheel_radius {h.wheel_radius} x multiplier {h.wheel_radius_multiplier}, "
            f"wheel_separation {h.wheel_separation} x multiplier {h.wheel_separation_multiplier}, wheel_friction "
            f"{h.wheel_friction}, slip_velocity {h.slip_velocity}, max_wheel_torque {h.max_wheel_torque}, "
            f"chassis_com {h.chassis_com}; time_step {config.time_step}, control_period_steps "
            f"{config.control_period_steps}.")


def markdown(points: Sequence[TrackingPoint], config, figures: Dict, command: str) -> str:
    """tracking.md: the parameters, the summary and one row per command."""
    lines = [
        "# Bullet Husky: steady-state tracking of cmd_vel",
        "",
        f"Made by `{command}` (`tf_node.sim.husky_tracking`). Each command held {figures['hold_s']} s of sim time "
        f"from rest, measured over the last {figures['window_s']} s; tolerance: within "
        f"{REL_TOL:.0%} of the command and at least {ABS_TOL} (m/s, rad/s); odometry within {ODOMETRY_TOL:.0%} "
        "of the mean over each control period.",
        "",
        _parameters(config),
        "",
        f"* within tolerance: **{figures['passing']} of {figures['points']}** commands",
    ]
    yaw, speed = figures["worst_relative_yaw_error"], figures["worst_relative_speed_error"]
    if yaw:
        lines.append(f"* worst yaw-rate error: **{yaw['value']:.1%}** at {yaw['command']} "
                     f"({yaw['yaw_rate']:.3f} rad/s)")
    if speed:
        lines.append(f"* worst speed error: **{speed['value']:.1%}** at {speed['command']} "
                     f"({speed['speed']:.3f} m/s)")
    if figures["max_in_place_drift_m_s"] is not None:
        lines.append(f"* largest in-place drift: **{figures['max_in_place_drift_m_s']:.4f} m/s**")
    lines += [
        f"* largest odometry error against the per-period mean: **{figures['max_odometry_error']:.2%}** "
        f"(the instantaneous velocity, as odometry reported before: {figures['max_instant_velocity_error']:.1%})",
        "",
        "| linear cmd | angular cmd | yaw rate | yaw error | forward | lateral | speed | speed error | odometry "
        "error | ok |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|",
    ]
    for p in points:
        ok = "yes" if p.yaw_ok() and p.speed_ok() else "**no**"
        lines.append(f"| {p.linear_cmd:+.1f} | {p.angular_cmd:+.1f} | {p.yaw_rate:+.3f} | {p.yaw_error:.3f} | "
                     f"{p.forward:+.3f} | {p.lateral:+.3f} | {p.speed:.3f} | {p.speed_error:.3f} | "
                     f"{p.odometry_error:.2%} | {ok} |")
    return "\n".join(lines) + "\n"


def plot(points: Sequence[TrackingPoint], path: str) -> None:
    """Command against measurement: yaw rate per commanded yaw rate (one line per linear command), speed per
    commanded speed (one line per angular command; signed as the forward velocity), both with the tolerance
    band, and each command's larger error as a fraction of its tolerance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_yaw, ax_speed, ax_map) = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, measured, cmd_key, group_key, label, group_label in (
            (ax_yaw, lambda p: p.yaw_rate, "angular_cmd", "linear_cmd", "yaw rate (rad/s)", "linear"),
            (ax_speed, lambda p: math.copysign(p.speed, p.forward), "linear_cmd", "angular_cmd", "speed (m/s)",
             "angular")):
        commands = sorted({getattr(p, cmd_key) for p in points})
        span = np.linspace(min(commands), max(commands), 50)
        band = np.maximum(REL_TOL * np.abs(span), ABS_TOL)
        ax.fill_between(span, span - band, span + band, color="0.85", label="tolerance")
        ax.plot(span, span, color="0.5", lw=0.8, label="measured = commanded")
        for group in sorted({getattr(p, group_key) for p in points}):
            row = sorted((p for p in points if getattr(p, group_key) == group), key=lambda p: getattr(p, cmd_key))
            ax.plot([getattr(p, cmd_key) for p in row], [measured(p) for p in row], "o-", ms=4,
                    label=f"{group_label} {group:+.1f}")
        ax.set_xlabel(f"commanded {label}")
        ax.set_ylabel(f"measured {label}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    ax_yaw.set_title("yaw rate, by commanded linear speed")
    ax_speed.set_title("speed, by commanded yaw rate")
    linears = sorted({p.linear_cmd for p in points})
    angulars = sorted({p.angular_cmd for p in points})
    worst = np.full((len(linears), len(angulars)), np.nan)
    for p in points:
        worst[linears.index(p.linear_cmd), angulars.index(p.angular_cmd)] = max(
            p.yaw_error / tolerance(p.angular_cmd), p.speed_error / tolerance(p.linear_cmd))
    image = ax_map.imshow(worst, origin="lower", cmap="RdYlGn_r", vmin=0.0, vmax=2.0, aspect="auto")
    for i in range(len(linears)):
        for j in range(len(angulars)):
            ax_map.text(j, i, f"{worst[i, j]:.2f}", ha="center", va="center", fontsize=8)
    ax_map.set_xticks(range(len(angulars)), [f"{w:+.1f}" for w in angulars])
    ax_map.set_yticks(range(len(linears)), [f"{v:+.1f}" for v in linears])
    ax_map.set_xlabel("commanded angular.z (rad/s)")
    ax_map.set_ylabel("commanded linear.x (m/s)")
    ax_map.set_title("larger error / tolerance (<= 1 passes)")
    fig.colorbar(image, ax=ax_map)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_results(points: Sequence[TrackingPoint], config, out_dir: str, hold_s: float,
                  window_s: float, command: str) -> Dict:
    """tracking.json, tracking.md, tracking.png in ``out_dir``; returns the summary."""
    os.makedirs(out_dir, exist_ok=True)
    figures = summary(points)
    figures.update(hold_s=hold_s, window_s=window_s)
    with open(os.path.join(out_dir, "tracking.json"), "w") as f:
        world = ({"world": "generic", "files": [os.path.relpath(p, PACKAGE_DIR) for p in GENERIC_FILES]}
                 if config == "generic" else
                 {"husky": dataclasses.asdict(config.husky), "time_step": config.time_step,
                  "control_period_steps": config.control_period_steps})
        json.dump(dict({"command": command, "summary": figures}, **world, points=[p.to_dict() for p in points]),
                  f, indent=1)
    with open(os.path.join(out_dir, "tracking.md"), "w") as f:
        f.write(markdown(points, config, figures, command))
    plot(points, os.path.join(out_dir, "tracking.png"))
    return figures


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point: ``python -m tf_node.sim.husky_tracking [--out DIR] [--calibrate]``."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/husky", help="folder for tracking.json, .md, .png")
    parser.add_argument("--config", help="world YAML (WorldConfig keys); default: the built-in Husky world")
    parser.add_argument("--hold", type=float, default=3.0, help="sim seconds each command is held")
    parser.add_argument("--window", type=float, default=1.5, help="sim seconds measured at the end of the hold")
    parser.add_argument("--world", choices=("class", "generic"), default="generic",
                        help="the Husky as the generic world's configuration (what husky_world.launch and the "
                             "studies run), or the HuskyWorld class it replaced (kept as make sim-bench's baseline)")
    parser.add_argument("--calibrate", action="store_true",
                        help="fit wheel_radius_multiplier and wheel_separation_multiplier, print them, then sweep")
    args = parser.parse_args(argv)
    if args.world == "generic" and (args.config or args.calibrate):
        parser.error("--world generic takes its configuration from config/robots/ (no --config or --calibrate)")
    if args.world == "generic":
        config = "generic"
    elif args.config:
        import yaml
        with open(args.config) as f:
            config = WorldConfig.from_dict(yaml.safe_load(f))
    else:
        config = WorldConfig(world="husky")
    if config != "generic":
        config.validate()
        config.mode, config.fast = "lockstep", True  # no ROS here; only the physics matters
    if args.calibrate:
        radius, separation, history = calibrate(config, hold_s=args.hold, window_s=args.window)
        for i, step in enumerate(history):
            print(f"iteration {i}: speed gain {step['speed_gain']:.4f}, yaw gain {step['yaw_gain']:.4f} -> "
                  f"wheel_radius_multiplier {step['wheel_radius_multiplier']:.4f}, "
                  f"wheel_separation_multiplier {step['wheel_separation_multiplier']:.4f}")
    points = sweep(config, hold_s=args.hold, window_s=args.window)
    command = "python -m tf_node.sim.husky_tracking " + " ".join(argv if argv is not None else sys.argv[1:])
    figures = write_results(points, config, args.out, args.hold, args.window, command.strip())
    print(markdown(points, config, figures, command.strip()))
    return 0 if figures["passing"] == figures["points"] and figures["max_odometry_error"] <= ODOMETRY_TOL else 1


if __name__ == "__main__":
    sys.exit(main())

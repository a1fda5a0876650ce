"""The RL study's figures from its runs: per framework and algorithm the aggregate over seeds, the comparison of
tf_node with SB3, and the README's tables as markdown (``results_dir/summary.md``).

``summary.json``'s layout (``make rl``): ``tasks.TASK.algorithms`` lists the task's algorithms in run order, and
``tasks.TASK.ALGORITHM`` holds ``ours``, ``sb3`` (:func:`aggregate`) and ``comparison`` (:func:`comparison`), e.g.
``tasks.husky_goal.td3.ours.final_success_rate_mean``. A summary written before the study ran several algorithms
has ``tasks.TASK.ours`` and ``sb3`` directly; :func:`algorithms_of` reads both.

python -m tf_node.studies.rl.report results/rl/summary.json     # summary.md again from a run's summary
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
from typing import Any, Dict, List, Optional, Sequence, Tuple

from tf_node.studies.rl.study import TaskConfig

RATE = 0.8
"""The success rate of "steps to 80 %" and of the dips' reference point."""
FRAMEWORKS = ("ours", "sb3")
COLUMNS = {"ours": "tf_node over ROS", "sb3": "SB3 on the env"}
TASK_ROWS = {"husky_goal": "Husky to goals 0.5-3 m (within 0.2 m in 15 s)",
             "ur10_reach": "UR10 to spheres (within 5 cm in 5 s)",
             "panda_reach": "Panda to goals (within 5 cm in 5 s)"}
FINAL_TARGETS = {"husky_goal": 0.95, "ur10_reach": 0.90, "panda_reach": 0.90}
"""The README's targets for the final success rate of each task (both frameworks)."""
STEPS_TARGET, WALL_TARGET, WORST_SEED_TARGET = 1.2, 1.5, 0.05
"""The README's targets: tf_node's steps to 80 % at most 1.2x SB3's, its wall per 1,000 env steps at most 1.5x;
issue #29's: every framework's worst seed's final success within 5 points of its mean."""


def steps_to(curve: List[Dict[str, Any]], rate: float = RATE) -> Optional[int]:
    """Environment steps at the first learning-curve point with a success rate of at least ``rate``."""
    return next((int(p["env_steps"]) for p in curve if p["success_rate"] >= rate), None)


def lowest_after(curve: List[Dict[str, Any]], rate: float = RATE) -> Optional[float]:
    """The lowest success rate of the curve from its first point at ``rate`` on (that point included); None
    when it never gets there. A curve that holds what it learned gives at least ``rate``."""
    first = next((i for i, p in enumerate(curve) if p["success_rate"] >= rate), None)
    return None if first is None else min(float(p["success_rate"]) for p in curve[first:])


def aggregate(config: TaskConfig, runs: List[Dict[str, Any]], framework: str) -> Dict[str, Any]:
    """One framework's seeds of one task and algorithm (``config.hyper.algorithm``): means, medians, per seed."""
    if not runs:
        raise ValueError(f"{framework} {config.hyper.algorithm}: no runs to aggregate")
    finals = [r["final"]["success_rate"] for r in runs]
    reached = [steps_to(r["curve"]) for r in runs]
    reached_values = [s for s in reached if s is not None]
    walls = [r["wall_s_per_1k_env_steps"] for r in runs]
    mean = statistics.fmean(finals)
    return {
        "algorithm": config.hyper.algorithm,
        "seeds": [r["seed"] for r in runs],
        "env_steps": config.env_steps,
        "final_success_rate_mean": mean,
        "final_success_rate_std": statistics.pstdev(finals),
        "final_success_rate_per_seed": finals,
        "final_success_rate_worst": min(finals),
        "worst_seed_below_mean": mean - min(finals),
        "final_return_mean": statistics.fmean(r["final"]["mean_return"] for r in runs),
        "steps_to_80pct_success_median": statistics.median(reached_values) if len(reached_values) == len(runs) else None,
        "steps_to_80pct_success_per_seed": reached,
        "lowest_after_80pct_per_seed": [lowest_after(r["curve"]) for r in runs],
        "wall_s_per_1k_env_steps": statistics.median(walls),
        "wall_s_per_1k_env_steps_per_seed": walls,
        "gradient_steps_per_env_step": statistics.fmean(r["gradient_steps"] / max(1, r["env_steps"]) for r in runs),
        "actors": config.actors if framework == "ours" else 1,
        "final_eval_episodes": config.final_eval_episodes,
        "runs": runs,
    }


def comparison(frameworks: Dict[str, Any]) -> Dict[str, Any]:
    """tf_node over SB3 for one task and algorithm: steps to 80 % (medians) and wall per 1,000 env steps."""
    ours, sb3 = frameworks.get("ours"), frameworks.get("sb3")
    if not ours or not sb3:
        return {}
    ratio_steps = (ours["steps_to_80pct_success_median"] / sb3["steps_to_80pct_success_median"]
                   if ours["steps_to_80pct_success_median"] and sb3["steps_to_80pct_success_median"] else None)
    return {"steps_to_80pct_ratio_ours_over_sb3": ratio_steps,
            "wall_per_1k_ratio_ours_over_sb3": ours["wall_s_per_1k_env_steps"] / sb3["wall_s_per_1k_env_steps"]}


def algorithms_of(task: Dict[str, Any]) -> Dict[str, Dict[str, Any]]:
    """A task's entry of summary.json as ``{algorithm: {"ours": ..., "sb3": ..., "comparison": ...}}``, in run
    order, from either layout (see the module docstring)."""
    if "algorithms" in task:
        return {name: task[name] for name in task["algorithms"]}
    frameworks = {f: task[f] for f in FRAMEWORKS if f in task}
    if not frameworks:
        raise ValueError(f"a task of summary.json has neither algorithms nor frameworks: keys {sorted(task)}")
    algorithm = next(iter(frameworks.values()))["algorithm"]
    return {algorithm: dict(frameworks, comparison=task.get("comparison", {}))}


# -- the README's tables ---------------------------------------------------------------------------------------
def _percent(value: float) -> str:
    text = f"{100 * value:.1f}"
    return (text[:-2] if text.endswith(".0") else text) + " %"


def _steps(entry: Dict[str, Any]) -> str:
    per_seed = entry["steps_to_80pct_success_per_seed"]
    reached = [s for s in per_seed if s is not None]
    if not reached:
        return "not reached"
    span = f"{min(reached):,}-{max(reached):,}" if min(reached) != max(reached) else ""
    if entry["steps_to_80pct_success_median"] is None:
        return f"– ({len(reached)} of {len(per_seed)} seeds reached it: {span or f'{reached[0]:,}'})"
    return f"{entry['steps_to_80pct_success_median']:,.0f}" + (f" ({span})" if span else "")


def _lowest(entry: Dict[str, Any]) -> str:
    # A summary from before these keys has the runs' curves and finals: the same figures from them.
    values = entry.get("lowest_after_80pct_per_seed") or [lowest_after(r["curve"]) for r in entry["runs"]]
    if all(v is None for v in values):
        return "never at 80 %"
    return "/".join("–" if v is None else f"{100 * v:.0f}" for v in values) + " %"


def _cell(framework: str, entry: Dict[str, Any], comparison_: Dict[str, Any], row: str) -> str:
    if row == "final":
        return f"{_percent(entry['final_success_rate_mean'])} ± {100 * entry['final_success_rate_std']:.1f}"
    if row == "steps":
        return _steps(entry)
    if row == "wall":
        ratio = comparison_.get("wall_per_1k_ratio_ours_over_sb3") if framework == "ours" else None
        return f"{entry['wall_s_per_1k_env_steps']:.2f} s" + (f" ({ratio:.2f} ×)" if ratio is not None else "")
    if row == "lowest":
        return _lowest(entry)
    if row == "worst":
        worst = entry.get("final_success_rate_worst", min(r["final"]["success_rate"] for r in entry["runs"]))
        return f"{_percent(worst)} ({100 * (entry['final_success_rate_mean'] - worst):.1f} points)"
    raise ValueError(f"unknown row {row!r}")


def markdown(summary: Dict[str, Any], frameworks: Sequence[str] = FRAMEWORKS) -> str:
    """One table per algorithm, the README's layout: every task's final success, steps to 80 %, wall per 1,000
    env steps, each seed's lowest in-loop point after first reaching 80 %, the worst seed against the mean;
    then gradient steps per env step."""
    tables: Dict[str, List[tuple]] = {}
    for name, task in summary["tasks"].items():
        for algorithm, entry in algorithms_of(task).items():
            tables.setdefault(algorithm, []).append((name, entry))
    out = []
    for algorithm, tasks in tables.items():
        present = [f for f in frameworks if any(f in entry for _, entry in tasks)]
        seeds = sorted({len(entry[f]["seeds"]) for _, entry in tasks for f in present})
        plural = "s" if max(seeds) != 1 else ""
        header = (f"| `summary.json` ({algorithm.upper()}, {'/'.join(map(str, seeds))} seed{plural} each) | "
                  + " | ".join(COLUMNS[f] for f in present) + " | target |")
        lines = [header, "|---" * (len(present) + 2) + "|"]
        for name, entry in tasks:
            first = next(entry[f] for f in present if f in entry)
            target = FINAL_TARGETS.get(name)
            rows = [("final", f"{TASK_ROWS.get(name, name)}, {first['env_steps']:,} steps: final success",
                     f"≥ {_percent(target)}" if target is not None else ""),
                    ("steps", "env steps to 80 % success (median; range over seeds)", f"≤ {STEPS_TARGET} × SB3"),
                    ("wall", "wall time per 1,000 env steps (median)", f"≤ {WALL_TARGET} × SB3"),
                    ("lowest", "each seed's lowest in-loop point after first reaching 80 %", ""),
                    ("worst", "worst seed's final success (below the mean)",
                     f"≤ {100 * WORST_SEED_TARGET:.0f} points")]
            for row, label, goal in rows:
                cells = [_cell(f, entry[f], entry.get("comparison", {}), row) if f in entry else "–" for f in present]
                lines.append(f"| {label} | " + " | ".join(cells) + f" | {goal} |")
        per_step = [" / ".join(f"{entry[f]['gradient_steps_per_env_step']:.2f}" for _, entry in tasks) if
                    all(f in entry for _, entry in tasks) else "–" for f in present]
        lines.append(f"| gradient steps per env step ({' / '.join(name for name, _ in tasks)}) | "
                     + " | ".join(per_step) + " | the same |")
        out.append("\n".join(lines))
    heading = f"From `{summary.get('command', '')}`, started {summary.get('started', '?')}"
    if summary.get("wall_s") is not None:
        heading += f", {summary['wall_s'] / 60:.1f} min in all"
    return heading + ".\n\n" + "\n\n".join(out) + "\n"


def write_markdown(summary: Dict[str, Any], path: str) -> str:
    with open(path, "w") as stream:
        stream.write(markdown(summary))
    return path


def summary_argument(description: str, argv=None) -> Tuple[Dict[str, Any], str]:
    """The command line of a module that redraws from a run's summary.json: (the summary, its folder)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("summary", nargs="?", default="results/rl/summary.json")
    args = parser.parse_args(argv)
    with open(args.summary) as stream:
        return json.load(stream), os.path.dirname(os.path.abspath(args.summary))


def main(argv=None) -> None:
    summary, folder = summary_argument("The RL study's tables (summary.md) again, from its summary.json.", argv)
    print(write_markdown(summary, os.path.join(folder, "summary.md")))


if __name__ == "__main__":
    main()

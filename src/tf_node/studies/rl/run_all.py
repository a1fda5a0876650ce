"""Case study 3 end to end: tf_node over ROS and Stable-Baselines3 on the same tasks, seeds and budgets.

    python -m tf_node.studies.rl.run_all --config config/rl_full.yaml      # make rl

For each task (husky_goal, ur10_reach, panda_reach) and seed: tf_node through launch/rl.launch (two lockstep bullet
worlds feeding one replay, a process learner at one update per transition), then SB3 on the task's
gymnasium env with the same hyperparameters and environment-step budget. Both are finally evaluated on
the same 100 held-out episodes. Writes results_dir/summary.json and one learning-curve PNG per task.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import Any, Dict, List, Optional

from tqdm import tqdm

from tf_node.studies.rl import ours, plots, sb3_run
from tf_node.studies.rl.study import StudyConfig, TaskConfig, load_study
from tf_node.studies.vdp.evaluate import write_summary

def steps_to(curve: List[Dict[str, Any]], rate: float = 0.8) -> Optional[int]:
    """Environment steps at the first learning-curve point with a success rate of at least ``rate``."""
    return next((int(p["env_steps"]) for p in curve if p["success_rate"] >= rate), None)


def aggregate(config: TaskConfig, runs: List[Dict[str, Any]], framework: str) -> Dict[str, Any]:
    finals = [r["final"]["success_rate"] for r in runs]
    reached = [steps_to(r["curve"]) for r in runs]
    reached_values = [s for s in reached if s is not None]
    walls = [r["wall_s_per_1k_env_steps"] for r in runs]
    return {
        "algorithm": config.hyper.algorithm,
        "seeds": [r["seed"] for r in runs],
        "env_steps": config.env_steps,
        "final_success_rate_mean": statistics.fmean(finals),
        "final_success_rate_std": statistics.pstdev(finals),
        "final_return_mean": statistics.fmean(r["final"]["mean_return"] for r in runs),
        "steps_to_80pct_success_median": statistics.median(reached_values) if len(reached_values) == len(runs) else None,
        "steps_to_80pct_success_per_seed": reached,
        "wall_s_per_1k_env_steps": statistics.median(walls),
        "wall_s_per_1k_env_steps_per_seed": walls,
        "gradient_steps_per_env_step": statistics.fmean(r["gradient_steps"] / max(1, r["env_steps"]) for r in runs),
        "actors": config.actors if framework == "ours" else 1,
        "final_eval_episodes": config.final_eval_episodes,
        "runs": runs,
    }


def comparison(task: Dict[str, Any]) -> Dict[str, Any]:
    ours_, sb3 = task.get("ours"), task.get("sb3")
    if not ours_ or not sb3:
        return {}
    ratio_steps = (ours_["steps_to_80pct_success_median"] / sb3["steps_to_80pct_success_median"]
                   if ours_["steps_to_80pct_success_median"] and sb3["steps_to_80pct_success_median"] else None)
    return {"steps_to_80pct_ratio_ours_over_sb3": ratio_steps,
            "wall_per_1k_ratio_ours_over_sb3": ours_["wall_s_per_1k_env_steps"] / sb3["wall_s_per_1k_env_steps"]}


def run(study: StudyConfig, command: str = "") -> Dict[str, Any]:
    results_dir, work_dir = study.path(study.results_dir), study.path(study.work_dir)
    summary: Dict[str, Any] = {"tasks": {}, "seeds": study.seeds, "command": command,
                               "started": time.strftime("%F %T")}
    started = time.monotonic()
    for name, config in study.tasks.items():
        runs: Dict[str, List[Dict[str, Any]]] = {f: [] for f in study.frameworks}
        for seed in study.seeds:
            for framework in study.frameworks:
                with tqdm(total=config.env_steps, desc=f"{name} {framework} seed {seed}", unit="step",
                          dynamic_ncols=True, mininterval=1.0) as bar:
                    def progress(done: int, bar=bar) -> None:
                        bar.update(max(0, min(done, bar.total) - bar.n))
                    if framework == "ours":
                        result = ours.run_seed(name, config, seed, work_dir, progress)
                    else:
                        result = sb3_run.run_seed(name, config, seed, progress)
                result["seed"] = seed
                runs[framework].append(result)
                tqdm.write(f"{name} {framework} seed {seed}: final success {result['final']['success_rate']:.0%}, "
                           f"{result['wall_s_per_1k_env_steps']:.2f} s per 1k env steps, "
                           f"80 % at {steps_to(result['curve'])} steps")
        task = {f: aggregate(config, r, f) for f, r in runs.items()}
        task["comparison"] = comparison(task)
        task["figure"] = os.path.relpath(plots.learning_curves(name, runs, os.path.join(results_dir, f"{name}.png"),
                                                                plots.TITLES[name]), results_dir)
        summary["tasks"][name] = task
        write_summary(os.path.join(results_dir, "summary.json"), summary)  # after each task: nothing is lost
    summary["wall_s"] = round(time.monotonic() - started, 1)
    write_summary(os.path.join(results_dir, "summary.json"), summary)
    return summary


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/rl_full.yaml")
    args = parser.parse_args(argv)
    study = load_study(args.config)
    summary = run(study, f"python -m tf_node.studies.rl.run_all --config {args.config}")
    for name, task in summary["tasks"].items():
        for framework in study.frameworks:
            t = task[framework]
            print(f"{name:11s} {framework:4s} success {t['final_success_rate_mean']:.1%} +- {t['final_success_rate_std']:.1%}"
                  f"  80 % at {t['steps_to_80pct_success_median']}  {t['wall_s_per_1k_env_steps']:.2f} s/1k steps")
        print(f"{name:11s} ours/sb3: {task['comparison']}")


if __name__ == "__main__":
    main()

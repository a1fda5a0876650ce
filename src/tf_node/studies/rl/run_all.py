"""Case study 3 end to end: tf_node over ROS and Stable-Baselines3 on the same tasks, seeds and budgets.

    python -m tf_node.studies.rl.run_all --config config/rl_full.yaml      # make rl

For each task (husky_goal, ur10_reach, panda_reach), each of its algorithms (td3, sac) and each seed: tf_node
through launch/rl.launch (two lockstep bullet worlds feeding one replay, a process learner at one update per
transition), then SB3 on the task's gymnasium env with the same algorithm, hyperparameters and
environment-step budget. Both are finally evaluated on the same 100 held-out episodes. Writes
results_dir/summary.json (layout: tf_node.studies.rl.report), summary.md (the README's tables, one per
algorithm) and one learning-curve PNG per task (a row per algorithm).
"""
from __future__ import annotations

import argparse
import os
import time
from typing import Any, Dict, List

from tqdm import tqdm

from tf_node.studies.rl import ours, plots, sb3_run
from tf_node.studies.rl.report import aggregate, comparison, markdown, steps_to, write_markdown
from tf_node.studies.rl.study import StudyConfig, load_study
from tf_node.studies.vdp.evaluate import write_summary


def run(study: StudyConfig, command: str = "") -> Dict[str, Any]:
    results_dir, work_dir = study.path(study.results_dir), study.path(study.work_dir)
    summary: Dict[str, Any] = {"tasks": {}, "seeds": study.seeds, "command": command,
                               "started": time.strftime("%F %T")}
    started = time.monotonic()
    for name, task_config in study.tasks.items():
        task: Dict[str, Any] = {"algorithms": []}  # those done so far: a summary written mid-run reads as it is
        curves: Dict[str, Dict[str, List[Dict[str, Any]]]] = {}
        for algorithm in task_config.algorithms:
            config = task_config.for_algorithm(algorithm)
            runs = curves[algorithm] = {f: [] for f in study.frameworks}
            for seed in study.seeds:
                for framework in study.frameworks:
                    with tqdm(total=config.env_steps, desc=f"{name} {algorithm} {framework} seed {seed}", unit="step",
                              dynamic_ncols=True, mininterval=1.0) as bar:
                        def progress(done: int, bar=bar) -> None:
                            bar.update(max(0, min(done, bar.total) - bar.n))
                        if framework == "ours":
                            result = ours.run_seed(name, config, seed, work_dir, progress)
                        else:
                            result = sb3_run.run_seed(name, config, seed, progress)
                    result["seed"] = seed
                    runs[framework].append(result)
                    tqdm.write(f"{name} {algorithm} {framework} seed {seed}: final success "
                               f"{result['final']['success_rate']:.0%}, {result['wall_s_per_1k_env_steps']:.2f} s per "
                               f"1k env steps, 80 % at {steps_to(result['curve'])} steps")
            entry = {f: aggregate(config, r, f) for f, r in runs.items()}
            entry["comparison"] = comparison(entry)
            task[algorithm] = entry
            task["algorithms"].append(algorithm)
            task["figure"] = os.path.relpath(plots.learning_curves(name, curves, os.path.join(results_dir, f"{name}.png"),
                                                                    plots.TITLES[name]), results_dir)
            summary["tasks"][name] = task
            write_summary(os.path.join(results_dir, "summary.json"), summary)  # after each algorithm: nothing is lost
            write_markdown(summary, os.path.join(results_dir, "summary.md"))
    summary["wall_s"] = round(time.monotonic() - started, 1)
    write_summary(os.path.join(results_dir, "summary.json"), summary)
    write_markdown(summary, os.path.join(results_dir, "summary.md"))
    return summary


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default="config/rl_full.yaml")
    args = parser.parse_args(argv)
    study = load_study(args.config)
    summary = run(study, f"python -m tf_node.studies.rl.run_all --config {args.config}")
    print(markdown(summary))


if __name__ == "__main__":
    main()

"""Offline stage: tf_node's offline training on the stored data set, one roslaunch per trial.

    python -m tf_node.studies.vdp.offline --config config/vdp_full.yaml [--trials 1]

Each trial writes ``offline/trial_i/{node.yaml, offline.csv, offline.pt}`` under the study's work_dir
(``offline_bag/...`` when it trains from the record stage's bag).
"""
from __future__ import annotations

import os
from typing import Callable, Dict, List, Optional

from tf_node.studies.vdp.launcher import RosSession, StageError, wait_until, write_node_config
from tf_node.studies.vdp.stage_cli import Trials, each_trial, run_alone, stage_main
from tf_node.studies.vdp.study import StudyConfig


def run_trial(session: RosSession, study: StudyConfig, trial: int, datasets: Dict[str, str],
              progress: Optional[Callable[[int], None]] = None, stage_name: str = "offline") -> Dict[str, str]:
    """Train one network offline through tf_node; returns the paths of its CSV log and checkpoint.

    ``datasets["train"]`` is an ``.npz`` or a bag (``offline_bag``: read through the VDP TFs). The node runs as a
    batch job (``offline.exit_when_done``): it writes the checkpoint and exits, and roslaunch with it.
    """
    stage = getattr(study, stage_name)
    folder = os.path.join(study.path(study.work_dir), stage_name, f"trial_{trial}")
    paths = {"csv": os.path.join(folder, "offline.csv"), "checkpoint": os.path.join(folder, "offline.pt")}
    for path in paths.values():
        if os.path.exists(path):
            os.unlink(path)
    config = write_node_config(study.path(stage.node_config), {
        "seed": study.seed + trial,
        "transfer": {"params": {"mu": study.mu}},
        "offline": {"dataset": datasets["train"], "test_dataset": datasets["test"], "max_updates": stage.updates,
                    "eval_every": stage.eval_every, "log_csv": paths["csv"], "exit_when_done": True},
        "bags": {"cache_dir": os.path.join(study.path(study.work_dir), "bag_cache")},
        "checkpoint_path": paths["checkpoint"]}, os.path.join(folder, "node.yaml"))
    with session.launch("vdp_offline.launch", {"config": config}, f"{stage_name}_{trial}.log") as launch:
        def done() -> bool:
            if progress is not None and os.path.exists(paths["csv"]):
                progress(_last_update(paths["csv"]))
            return not launch.alive()
        wait_until(done, stage.timeout_s, f"{stage_name} trial {trial}", period=0.3)
        if not os.path.isfile(paths["checkpoint"]):
            raise StageError(f"{stage_name} trial {trial}: tf_node exited without writing {paths['checkpoint']} "
                             f"({launch.log_path}):\n{launch.tail()}")
    return paths


def _last_update(csv_path: str) -> int:
    with open(csv_path) as stream:
        lines = stream.read().strip().splitlines()
    try:
        return int(float(lines[-1].split(",")[0])) if len(lines) > 1 else 0
    except ValueError:
        return 0


def run_trials(session: RosSession, study: StudyConfig, data: Dict[str, str], name: str = "offline") -> Trials:
    """Every trial of the stage ``name`` (``offline``, ``offline_bag``)."""
    return each_trial(study, name, lambda trial, progress: run_trial(session, study, trial, data, progress, name))


def _run(study: StudyConfig, args) -> None:
    run_alone(study, "offline", args.trials, lambda session, data: run_trials(session, study, data))


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("offline", _run, argv)


if __name__ == "__main__":
    main()

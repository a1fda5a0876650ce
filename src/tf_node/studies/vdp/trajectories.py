"""Drive stage: the trained network steers the Husky from each start pose (thesis figure 16).

    python -m tf_node.studies.vdp.trajectories --config config/vdp_full.yaml --checkpoint PATH

tf_node loads the checkpoint and only acts (``learners.start_learning: false``); the relay puts the
Husky at each start in turn and records the poses into ``trajectories/husky.csv``.
"""
from __future__ import annotations

import os
from typing import Callable, List, Optional

from tf_node.studies.vdp.launcher import (RosSession, husky_loop_links, start_lockstep_world, wait_until,
                                          write_node_config)
from tf_node.studies.vdp.stage_cli import prepare_data, ros_session, stage_main
from tf_node.studies.vdp.study import StudyConfig

CONTROL_PERIOD_S = 0.02
"""The world's control period (config/worlds/empty.yaml: 5 steps of 4 ms)."""


def run(session: RosSession, study: StudyConfig, checkpoint: str,
        progress: Optional[Callable[[float], None]] = None) -> str:
    """Drive from every start; returns the CSV of recorded poses (segment, step, sim_time, x, y, yaw)."""
    stage = study.trajectories
    folder = os.path.join(study.path(study.work_dir), "trajectories")
    record = os.path.join(folder, "husky.csv")
    if os.path.exists(record):
        os.unlink(record)
    config = write_node_config(study.path(stage.node_config), {
        "seed": study.seed, "transfer": {"params": {"mu": study.mu}}, "load_checkpoint": checkpoint},
        os.path.join(folder, "node.yaml"))
    steps = int(round(stage.duration_s / CONTROL_PERIOD_S))
    args = {"config": config, "world_config": study.path(study.world_config), "mode": study.mode,
            "fast": study.fast, "seed": study.seed, "starts": stage.starts, "steps_per_start": steps,
            "record_csv": record}
    lockstep = study.mode == "lockstep"
    if lockstep:  # as the online stage: unpause once the loop is connected, never advance unanswered
        args.update(paused=True, lockstep_timeout=0.0)
    with session.launch("vdp_drive.launch", args, "drive.log") as launch:
        if lockstep:
            start_lockstep_world(husky_loop_links(odom_to_relay=True), "/husky", launch)
        wait_until(lambda: os.path.exists(record), stage.timeout_s, "drive", launch, period=0.2)
    return record


def _run(study: StudyConfig, args) -> None:
    prepare_data(study)
    with ros_session(study) as session:
        network = study.trajectories.network
        checkpoint = args.checkpoint or os.path.join(study.path(study.work_dir), network, "trial_0",
                                                     f"{'offline' if network == 'offline' else 'online'}.pt")
        print(run(session, study, checkpoint))


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("trajectories", _run, argv)


if __name__ == "__main__":
    main()

"""Online stage: the Husky drives in the bullet world while tf_node acts, stores experience and learns.

    python -m tf_node.studies.vdp.online --config config/vdp_full.yaml [--no-exploration] [--trials 1]

With ``respawn_every_steps > 0`` the relay (``scripts/vdp_explorer``) respawns the Husky at a random pose
every that many control periods (exploration); 0 is the thesis's run, where the robot only drives where
the network takes it. Each trial writes ``<stage>/trial_i/{node.yaml, online_eval.csv, online.pt}``.

Lockstep trials repeat exactly for a seed: the world starts paused and is unpaused only once the whole loop
(world -> tf_node -> relay -> world) is connected, it never advances without an answer
(``lockstep_timeout: 0``), and the relay forwards exactly ``max_steps`` commands, so that tf_node makes a fixed
number of actor steps and learner updates (``updates``) before the world stops and the checkpoint is saved.
"""
from __future__ import annotations

import os
import time
from typing import Callable, Dict, List, Optional

import yaml

from tf_node.studies.vdp.launcher import (RosSession, StageError, call_service, husky_loop_links,
                                          start_lockstep_world, wait_until, write_node_config)

STALL_S = 30.0
"""Lockstep: a trial whose update count has not moved for this long (wall s) stopped answering: fail early."""
from tf_node.studies.vdp.stage_cli import Trials, each_trial, run_alone, stage_main
from tf_node.studies.vdp.study import OnlineStage, StudyConfig


def run_trial(session: RosSession, study: StudyConfig, stage_name: str, trial: int, datasets: Dict[str, str],
              progress: Optional[Callable[[int], None]] = None) -> Dict[str, str]:
    """One online trial until ``updates`` learner updates; returns the paths of its CSV and checkpoint."""
    from std_srvs.srv import Trigger
    from tf_node.srv import Checkpoint, GetStatus

    stage: OnlineStage = getattr(study, stage_name)
    folder = os.path.join(study.path(study.work_dir), stage_name, f"trial_{trial}")
    paths = {"csv": os.path.join(folder, "online_eval.csv"), "checkpoint": os.path.join(folder, "online.pt")}
    for path in paths.values():
        if os.path.exists(path):
            os.unlink(path)
    seed = study.seed + trial
    config = write_node_config(study.path(stage.node_config), {
        "seed": seed,
        "transfer": {"params": {"mu": study.mu}},
        "evaluation": {"dataset": datasets["test"], "every_updates": stage.eval_every, "log_csv": paths["csv"]},
        "checkpoint_path": paths["checkpoint"]}, os.path.join(folder, "node.yaml"))
    lockstep = study.mode == "lockstep"
    args = {"config": config, "world_config": study.path(study.world_config), "mode": study.mode,
            "fast": study.fast, "seed": seed, "explore": stage.respawn_every_steps > 0,
            "every_steps": max(1, stage.respawn_every_steps)}
    if lockstep:
        args.update(paused=True, lockstep_timeout=0.0, max_steps=lockstep_steps(config, stage.updates))
    with session.launch("vdp_online.launch", args, f"{stage_name}_{trial}.log") as launch:
        if lockstep:
            start_lockstep_world(husky_loop_links(), "/husky", launch)
        last = {"updates": -1, "since": time.monotonic()}

        def done() -> bool:
            response = call_service("/tf_node/get_status", GetStatus, timeout=0.2)
            updates = response.status.learner_updates if response is not None else 0
            if progress is not None:
                progress(updates)
            if not lockstep:
                return updates >= stage.updates
            # lockstep: the relay stops after max_steps commands and the world with it; done once tf_node has
            # made its last update (the count has reached stage.updates and no longer moves)
            import rospy
            finished = rospy.get_param("/husky/vdp_explorer/done", False)
            if updates != last["updates"]:
                last.update(updates=updates, since=time.monotonic())
                return False
            if not finished and updates > 0 and time.monotonic() - last["since"] > STALL_S:
                raise StageError(f"{stage_name} trial {trial}: the lockstep loop stalled at {updates} updates "
                                 f"(no answer to an observation for {STALL_S:.0f} s; {launch.log_path}):\n"
                                 f"{launch.tail()}")
            return finished and updates >= stage.updates  # lockstep_steps makes it exactly stage.updates
        wait_until(done, stage.timeout_s, f"{stage_name} trial {trial}", launch, period=0.2)
        call_service("/tf_node/stop_learning", Trigger)
        response = call_service("/tf_node/save_checkpoint", Checkpoint, path=paths["checkpoint"])
        if response is None or not response.success:
            raise RuntimeError(f"{stage_name} trial {trial}: save_checkpoint failed: {response}")
    return paths


def lockstep_steps(node_config: str, updates: int) -> int:
    """Commands the relay forwards so that tf_node's serial learner makes exactly ``updates`` updates.

    tf_node steps once per observation: the first one and one per advance (= per forwarded command), i.e.
    ``steps + 1`` actor steps; the learner updates once per actor step from the step that fills the replay
    memory to ``replay.min_size`` on (``learners.updates_per_step`` each).
    """
    with open(node_config) as stream:
        values = yaml.safe_load(stream) or {}
    min_size = int(values.get("replay", {}).get("min_size", 250))
    per_step = int(values.get("learners", {}).get("updates_per_step", 1))
    return -(-updates // per_step) + min_size - 2


def run_trials(session: RosSession, study: StudyConfig, data: Dict[str, str], name: str) -> Trials:
    """Every trial of the online stage ``name`` (``online``, ``online_no_exploration``)."""
    return each_trial(study, name, lambda trial, progress: run_trial(session, study, name, trial, data, progress))


def _run(study: StudyConfig, args) -> None:
    name = "online_no_exploration" if args.no_exploration else "online"
    run_alone(study, name, args.trials, lambda session, data: run_trials(session, study, data, name))


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("online", _run, argv)


if __name__ == "__main__":
    main()

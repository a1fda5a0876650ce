"""Record stage (issue 15): the Husky driven by the exact field, recorded into a bag to train offline from.

    python -m tf_node.studies.vdp.bag --config config/vdp_full.yaml     # record, then the offline_bag trials

tf_node runs with the steering TF's ``steer_with: field`` (the exact field steers, learning off) in the
online stage's set-up: lockstep, respawns at random poses every ``respawn_every_steps`` control periods, the
relay forwarding ``samples - 1`` commands so that the world publishes exactly ``samples`` odometry messages.
``record:=true`` records tf_node's TF topics and stats into ``record/husky_field.bag``. The ``offline_bag``
stage then trains as the offline stage does, with that bag as ``offline.dataset``: the same positions and
targets come out of the TFs (``oscillator_velocity`` on the recorded odometry), so its test MSE should match
the ``.npz``'s within the trial spread.
"""
from __future__ import annotations

import os
import time
from typing import Dict, List, Optional

from tf_node.studies.vdp.launcher import (RosSession, StageError, call_service, husky_loop_links,
                                          start_lockstep_world, wait_until, write_node_config)
from tf_node.studies.vdp import offline
from tf_node.studies.vdp.stage_cli import Trials, run_alone, stage_main
from tf_node.studies.vdp.study import StudyConfig

RECORDER = "/tf_node_record"


def samples(study: StudyConfig) -> int:
    return study.record.samples or study.data.train


def record(session: RosSession, study: StudyConfig) -> str:
    """Drive and record; returns the bag's path."""
    from tf_node.srv import GetStatus

    stage = study.record
    count = samples(study)
    folder = os.path.join(study.path(study.work_dir), "record")
    bag = os.path.join(folder, "husky_field.bag")
    for path in (bag, bag + ".active"):
        if os.path.exists(path):
            os.unlink(path)
    config = write_node_config(study.path(stage.node_config), {
        "seed": study.seed, "transfer": {"params": {"mu": study.mu}},
        "checkpoint_path": os.path.join(folder, "record.pt")}, os.path.join(folder, "node.yaml"))
    if study.mode != "lockstep":
        raise StageError("record: needs mode lockstep (a fixed number of messages, nothing lost at the start)")
    args = {"config": config, "world_config": study.path(study.world_config), "mode": study.mode,
            "fast": study.fast, "seed": study.seed, "explore": stage.respawn_every_steps > 0,
            "every_steps": max(1, stage.respawn_every_steps), "paused": True, "lockstep_timeout": 0.0,
            # the world publishes one observation at the start and one per forwarded command
            "max_steps": count - 1, "record": True, "record_bag": bag}
    with session.launch("vdp_online.launch", args, "record.log") as launch:
        links = husky_loop_links() + [("/husky/bullet_sim", "/husky/odom", RECORDER)]
        start_lockstep_world(links, "/husky", launch)

        def steps() -> int:
            response = call_service("/tf_node/get_status", GetStatus, timeout=0.2)
            return response.status.actor_steps if response is not None else 0
        wait_until(lambda: steps() >= count, stage.timeout_s, "record", launch, period=0.2)
        time.sleep(1.0)  # the recorder's queue: its last messages reach the bag before SIGINT closes it
    wait_until(lambda: os.path.isfile(bag), 30, f"record: {bag} closed")
    from tf_node.data.bags import reader_class
    reader = reader_class("auto")(bag)
    try:
        recorded = {topic: n for topic, _, _, n in reader.connections()}.get("/husky/odom", 0)
    finally:
        reader.close()
    if recorded != count:  # the comparison with the .npz needs the same number of samples
        raise StageError(f"record: {bag} holds {recorded} odometry messages, tf_node stepped on {count} "
                         f"(the recorder lost some)")
    return bag


def run_trials(session: RosSession, study: StudyConfig, data: Dict[str, str]) -> Trials:
    """Record the exact-field drive, then the offline trials from that bag (test set: the same test.npz)."""
    print(f"record: the Husky driven by the exact field, {samples(study)} odometry messages", flush=True)
    recording = record(session, study)
    return offline.run_trials(session, study, {"train": recording, "test": data["test"]}, "offline_bag")


def _run(study: StudyConfig, args) -> None:
    run_alone(study, "offline_bag", args.trials, lambda session, data: run_trials(session, study, data))


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("bag", _run, argv)


if __name__ == "__main__":
    main()

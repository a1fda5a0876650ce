"""The whole VDP study (thesis section 3.1), end to end through roslaunch:

    python -m tf_node.studies.vdp.run_all --config config/vdp_full.yaml      # make vdp

1. data: 5,000 training and 2,000 test samples, uniform in the 5 m x 5 m state space;
2. offline: tf_node's offline stage, one launch per trial;
   record + offline_bag: the Husky driven by the exact field recorded into a bag (record:=true), and the
   offline stage trained from that bag through the TFs instead of the .npz (issue 15);
3. online: the Husky world + tf_node learning online, with respawn exploration;
4. online_no_exploration: the same without respawns (the thesis's set-up);
5. trajectories: the trained network drives the Husky from the start poses;
6. evaluation: figures and summary.json in results_dir.

Every stage runs on its own too: ``python -m tf_node.studies.vdp.{dataset,offline,bag,online,trajectories}``.
"""
from __future__ import annotations

import time
from typing import Any, Dict, List, Optional

from tf_node.studies.vdp import bag, offline, online, trajectories
from tf_node.studies.vdp.evaluate import ONLINE_STAGES, drive_checkpoint, evaluate_and_plot, print_summary
from tf_node.studies.vdp.stage_cli import prepare_data, ros_session, stage_main
from tf_node.studies.vdp.study import StudyConfig


def run(study: StudyConfig, stages=("offline", "offline_bag") + ONLINE_STAGES + ("trajectories",)) -> Dict[str, Any]:
    started = time.monotonic()
    data = prepare_data(study)
    runs: Dict[str, List[Dict[str, str]]] = {}
    record = None
    with ros_session(study) as session:
        if "offline" in stages and study.offline.trials > 0:
            runs["offline"] = offline.run_trials(session, study, data)
        if "offline_bag" in stages and study.offline_bag.trials > 0:
            runs["offline_bag"] = bag.run_trials(session, study, data)
        for name in ONLINE_STAGES:
            if name in stages and getattr(study, name).trials > 0:
                runs[name] = online.run_trials(session, study, data, name)
        if "trajectories" in stages and study.trajectories.starts:
            print(f"trajectories: the {study.trajectories.network} network drives from "
                  f"{len(study.trajectories.starts)} starts ({study.trajectories.duration_s:g} s each)", flush=True)
            record = trajectories.run(session, study, drive_checkpoint(study, runs))
    print("evaluation: figures and summary.json", flush=True)
    summary = evaluate_and_plot(study, data, runs, record, started)
    return summary


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("all", lambda study, args: print_summary(study, run(study)), argv)


if __name__ == "__main__":
    main()

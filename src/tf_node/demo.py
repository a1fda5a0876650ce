"""``make demo``: the short Van der Pol study, end to end through roslaunch, in a few minutes.

The bullet node with the Husky world, tf_node and the VDP transfer functions
(``transfer_functions/vdp_husky.py``) run as real ROS nodes: one offline trial, one online trial with
exploration, one trajectory driven by the trained network, then the figures. ``make vdp`` is the full
study (6 trials each, ``results/vdp``).

    python -m tf_node.demo [--config config/vdp_demo.yaml]
"""
from __future__ import annotations

import argparse
import time
from typing import List, Optional

from tf_node.studies.vdp.launcher import package_path
from tf_node.studies.vdp.evaluate import print_summary
from tf_node.studies.vdp.run_all import run
from tf_node.studies.vdp.study import load_study


def main(argv: Optional[List[str]] = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--config", default=package_path("config", "vdp_demo.yaml"))
    args = parser.parse_args(argv)
    study = load_study(args.config)
    print("tf_node demo: the Husky learns the Van der Pol field (thesis 3.1) -- offline, online, then drives "
          "with the trained network", flush=True)
    started = time.monotonic()
    summary = run(study)
    print_summary(study, summary)
    print(f"demo done in {time.monotonic() - started:.0f} s. Figures: {study.path(study.results_dir)}/fig*.png; "
          f"numbers: {study.path(study.results_dir)}/summary.json; the full study: make vdp", flush=True)


if __name__ == "__main__":
    main()

"""What every stage's command line shares: its arguments, the study's data sets, the private roscore.

Each stage module (``offline``, ``bag``, ``online``, ``trajectories``, ``evaluate``) owns its ``main`` and
hands :func:`stage_main` the function that runs it; this module imports none of them, so a stage and the
whole study (:mod:`.run_all`) sit on one side of it.
"""
from __future__ import annotations

import argparse
import contextlib
import os
from typing import Callable, Dict, Iterator, List, Optional

from tqdm import tqdm

from tf_node.studies.vdp import dataset
from tf_node.studies.vdp.launcher import RosSession
from tf_node.studies.vdp.study import StudyConfig, load_study


def stage_main(stage: str, run: Callable[[StudyConfig, argparse.Namespace], None],
               argv: Optional[List[str]] = None) -> None:
    """Command line of one stage (``offline``, ``online``, ``trajectories``, ...) or of the whole study:
    parse, load the study config, and ``run(study, args)``."""
    parser = argparse.ArgumentParser(description=f"VDP study: {stage}")
    parser.add_argument("--config", default="config/vdp_full.yaml", help="study config (default vdp_full.yaml)")
    parser.add_argument("--trials", type=int, help="override the stage's trial count")
    parser.add_argument("--no-exploration", action="store_true", help="online: the thesis's run without respawns")
    parser.add_argument("--checkpoint", help="trajectories: the network to drive with")
    args = parser.parse_args(argv)
    run(load_study(args.config), args)


def prepare_data(study: StudyConfig) -> Dict[str, str]:
    """The training and test sets in work_dir (made once per study config and seed)."""
    folder = os.path.join(study.path(study.work_dir), "data")
    return dataset.make(folder, study.data.train, study.data.test, study.seed, study.mu)


@contextlib.contextmanager
def ros_session(study: StudyConfig) -> Iterator[RosSession]:
    """The study's private roscore, closed whatever the stage does."""
    session = RosSession(os.path.join(study.path(study.work_dir), "ros"))
    try:
        yield session
    finally:
        session.close()


Trials = List[Dict[str, str]]
"""Each trial's paths (``csv``, ``checkpoint``), in trial order."""


def each_trial(study: StudyConfig, name: str,
               run_trial: Callable[[int, Callable[[int], None]], Dict[str, str]]) -> Trials:
    """``run_trial(trial, progress)`` for every trial of the stage ``name``, under one progress bar of the
    stage's updates (``progress`` takes the updates done in that trial)."""
    stage, results = getattr(study, name), []
    with tqdm(total=stage.trials * stage.updates, desc=name, unit="upd", dynamic_ncols=True, mininterval=0.5) as bar:
        for trial in range(stage.trials):
            base = trial * stage.updates
            results.append(run_trial(trial, lambda done: bar.update(max(0, min(base + done, bar.total) - bar.n))))
            bar.update(base + stage.updates - bar.n)
    return results


def run_alone(study: StudyConfig, name: str, trials: Optional[int],
              run_trials: Callable[[RosSession, Dict[str, str]], Trials]) -> None:
    """A stage run by itself: ``--trials`` overrides the count of ``name``, then its trials on the study's data
    sets and roscore, each trial's paths printed."""
    if trials is not None:
        getattr(study, name).trials = trials
    data = prepare_data(study)
    with ros_session(study) as session:
        for paths in run_trials(session, data):
            print(paths)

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

import argparse
import json
import os
import time
from typing import Any, Dict, List, Optional

from tqdm import tqdm

from tf_node.studies.vdp import bag, dataset, evaluate, offline, online, plots, trajectories
from tf_node.studies.vdp.launcher import RosSession
from tf_node.studies.vdp.steering import SteeringConstants
from tf_node.studies.vdp.study import StudyConfig, load_study

ONLINE_STAGES = ("online", "online_no_exploration")
FIELD_STAGES = ("offline",) + ONLINE_STAGES
"""The stages of the thesis's figures 14 and 15 (offline_bag has its own figure beside offline)."""


def prepare_data(study: StudyConfig) -> Dict[str, str]:
    """The training and test sets in work_dir (made once per study config and seed)."""
    folder = os.path.join(study.path(study.work_dir), "data")
    return dataset.make(folder, study.data.train, study.data.test, study.seed, study.mu)


def _bar(total: int, desc: str) -> tqdm:
    return tqdm(total=total, desc=desc, unit="upd", dynamic_ncols=True, mininterval=0.5)


def run_offline(session: RosSession, study: StudyConfig, data: Dict[str, str],
                name: str = "offline") -> List[Dict[str, str]]:
    stage, results = getattr(study, name), []
    with _bar(stage.trials * stage.updates, name) as bar:
        for trial in range(stage.trials):
            base = trial * stage.updates
            results.append(offline.run_trial(session, study, trial, data,
                                             lambda u: bar.update(max(0, min(base + u, bar.total) - bar.n)), name))
            bar.update(base + stage.updates - bar.n)
    return results


def run_online(session: RosSession, study: StudyConfig, data: Dict[str, str], name: str) -> List[Dict[str, str]]:
    stage, results = getattr(study, name), []
    with _bar(stage.trials * stage.updates, name) as bar:
        for trial in range(stage.trials):
            base = trial * stage.updates
            results.append(online.run_trial(session, study, name, trial, data,
                                            lambda u: bar.update(max(0, min(base + u, bar.total) - bar.n))))
            bar.update(base + stage.updates - bar.n)
    return results


def run_bag(session: RosSession, study: StudyConfig, data: Dict[str, str]) -> List[Dict[str, str]]:
    """Record the exact-field drive, then the offline trials from that bag (test set: the same test.npz)."""
    print(f"record: the Husky driven by the exact field, {bag.samples(study)} odometry messages", flush=True)
    recording = bag.record(session, study)
    return run_offline(session, study, {"train": recording, "test": data["test"]}, "offline_bag")


def bag_summary(study: StudyConfig, trials: List[Dict[str, str]]) -> Dict[str, Any]:
    """The recording behind offline_bag, read as trial 0's node read it (its config, its cache entry)."""
    from tf_node.config import load_config_file
    from tf_node.data import bags
    from tf_node.system import resolve_transfer_file

    node = load_config_file(os.path.join(os.path.dirname(trials[0]["csv"]), "node.yaml"))
    files = [resolve_transfer_file(f, node) for f in node.transfer.files]
    arrays, report = bags.load_bags(node.offline.dataset, bags.Conversion.of(node, files), node.bags.reader,
                                    True, node.resolve(node.bags.cache_dir))
    reader = bags.reader_class(node.bags.reader)(report.bags[0])
    try:
        topics = {topic: count for topic, _, _, count in reader.connections()}
    finally:
        reader.close()
    work = study.path(study.work_dir)
    return {"bag": os.path.relpath(report.bags[0], work), "topics": topics, "samples": report.samples,
            "rejected": report.rejected, "unpaired": report.unpaired,
            "read_seconds_first": round(report.seconds, 3) if not report.cached else None,
            "positions_min": arrays["input_0"].min(axis=0).round(3).tolist(),
            "positions_max": arrays["input_0"].max(axis=0).round(3).tolist()}


def drive_checkpoint(study: StudyConfig, runs: Dict[str, List[Dict[str, str]]]) -> str:
    network = study.trajectories.network
    if network not in runs or not runs[network]:
        raise ValueError(f"trajectories.network: {network!r} was not run (ran: {', '.join(runs)})")
    return runs[network][0]["checkpoint"]


def evaluate_and_plot(study: StudyConfig, data: Dict[str, str], runs: Dict[str, List[Dict[str, str]]],
                      record_csv: Optional[str], started: float, alone: bool = False) -> Dict[str, Any]:
    """Figures and summary.json from the stages' logs; returns the summary. ``wall_seconds`` counts from
    ``started`` (time.monotonic) to the end of the evaluation; run ``alone``, the evaluation keeps the
    previous summary's ``wall_seconds`` (the full run's) and writes its own time as ``evaluate_seconds``."""
    out = study.path(study.results_dir)
    os.makedirs(out, exist_ok=True)
    summary: Dict[str, Any] = {"mu": study.mu}
    curves, maps = {}, {}
    for name, trials in runs.items():
        max_updates = getattr(study, name).updates
        curves[name] = evaluate.curves([t["csv"] for t in trials], max_updates)
        networks = [evaluate.load_network(t["checkpoint"]) for t in trials]
        summary[name] = evaluate.stage_summary(curves[name], [evaluate.test_set_mse(n, data["test"])
                                                             for n in networks])
        maps[name] = evaluate.error_maps(networks[0], study.mu)
    if "offline" in curves:
        plots.mse_decay({"offline": curves["offline"]}, os.path.join(out, "fig12_offline_mse.png"),
                        "Offline training: test MSE decay")
    if "online" in curves:
        plots.mse_decay({k: curves[k] for k in ONLINE_STAGES if k in curves},
                        os.path.join(out, "fig13_online_mse.png"), "Online training: test MSE decay")
    plots.mse_decay({k: v for k, v in curves.items() if k in FIELD_STAGES},
                    os.path.join(out, "fig14_offline_vs_online_mse.png"), "Offline vs online")
    plots.error_maps({k: v for k, v in maps.items() if k in FIELD_STAGES}, study.mu,
                     os.path.join(out, "fig15_error_maps.png"))
    if "offline_bag" in curves:
        plots.mse_decay({k: curves[k] for k in ("offline", "offline_bag") if k in curves},
                        os.path.join(out, "fig17_bag_vs_npz_mse.png"),
                        "Offline: from the .npz vs from the recorded bag")
        summary["bag"] = bag_summary(study, runs["offline_bag"])
    stage = study.trajectories
    constants = SteeringConstants.from_mapping(_steering_params(study))
    references = evaluate.reference_trajectories(stage.starts, study.mu, stage.duration_s, constants,
                                                 study.path(study.world_config))
    plots.vector_field(references, study.mu, os.path.join(out, "fig09_vector_field.png"))
    summary["reference_trajectories"] = evaluate.trajectory_summary(references, stage.starts, study.mu,
                                                                    stage.reach_distance_m)
    if record_csv:
        driven = evaluate.read_trajectories(record_csv, len(stage.starts))
        plots.trajectories(references, driven, study.mu, os.path.join(out, "fig16_trajectories.png"),
                           stage.network)
        summary["trajectories"] = evaluate.trajectory_summary(driven, stage.starts, study.mu,
                                                              stage.reach_distance_m)
        summary["trajectories_network"] = stage.network
    summary["steering"] = constants.__dict__
    summary["mode"] = study.mode
    seconds = round(time.monotonic() - started, 1)
    summary_path = os.path.join(out, "summary.json")
    previous = {}
    if alone and os.path.isfile(summary_path):
        with open(summary_path) as stream:
            previous = json.load(stream)
    if "wall_seconds" in previous:
        summary["wall_seconds"] = previous["wall_seconds"]
        summary["evaluate_seconds"] = seconds
    else:
        summary["wall_seconds"] = seconds
    evaluate.write_summary(summary_path, summary)
    return summary


def _steering_params(study: StudyConfig) -> Dict[str, Any]:
    import yaml
    with open(study.path(study.trajectories.node_config)) as stream:
        return (yaml.safe_load(stream).get("transfer", {}).get("params", {}) or {}).get("steering", {})


def run(study: StudyConfig, stages=("offline", "offline_bag") + ONLINE_STAGES + ("trajectories",)) -> Dict[str, Any]:
    started = time.monotonic()
    work = study.path(study.work_dir)
    data = prepare_data(study)
    runs: Dict[str, List[Dict[str, str]]] = {}
    record = None
    session = RosSession(os.path.join(work, "ros"))
    try:
        if "offline" in stages and study.offline.trials > 0:
            runs["offline"] = run_offline(session, study, data)
        if "offline_bag" in stages and study.offline_bag.trials > 0:
            runs["offline_bag"] = run_bag(session, study, data)
        for name in ONLINE_STAGES:
            if name in stages and getattr(study, name).trials > 0:
                runs[name] = run_online(session, study, data, name)
        if "trajectories" in stages and study.trajectories.starts:
            print(f"trajectories: the {study.trajectories.network} network drives from "
                  f"{len(study.trajectories.starts)} starts ({study.trajectories.duration_s:g} s each)", flush=True)
            record = trajectories.run(session, study, drive_checkpoint(study, runs))
    finally:
        session.close()
    print("evaluation: figures and summary.json", flush=True)
    summary = evaluate_and_plot(study, data, runs, record, started)
    return summary


def collected_runs(study: StudyConfig):
    """What earlier stage runs left in work_dir: trials per stage and the drive's record (or None)."""
    work = study.path(study.work_dir)
    runs: Dict[str, List[Dict[str, str]]] = {}
    for name, csv_name, net in (("offline", "offline.csv", "offline.pt"),
                                ("offline_bag", "offline.csv", "offline.pt"),
                                ("online", "online_eval.csv", "online.pt"),
                                ("online_no_exploration", "online_eval.csv", "online.pt")):
        trials = []
        for trial in range(getattr(study, name).trials):
            folder = os.path.join(work, name, f"trial_{trial}")
            paths = {"csv": os.path.join(folder, csv_name), "checkpoint": os.path.join(folder, net)}
            if all(os.path.isfile(p) for p in paths.values()):
                trials.append(paths)
        if trials:
            runs[name] = trials
    record = os.path.join(work, "trajectories", "husky.csv")
    return runs, (record if os.path.isfile(record) else None)


def print_summary(study: StudyConfig, summary: Dict[str, Any]) -> None:
    out = study.path(study.results_dir)
    for name in ("offline", "offline_bag") + ONLINE_STAGES:
        if name in summary:
            s = summary[name]
            print(f"{name:>22}: {s['trials']} trials x {s['iterations']} updates, final test MSE "
                  f"{s['final_test_mse_mean']:.4f} +- {s['final_test_mse_std']:.4f}")
    for entry in summary.get("trajectories", []):
        print(f"{'trajectory':>22}: start {entry['start']} -> {entry['final_distance_to_limit_cycle_m']:.3f} m "
              f"from the limit cycle ({'reached' if entry['reached'] else 'NOT reached'})")
    print(f"wall time {summary['wall_seconds']:.0f} s; results in {out}/ (summary.json, fig*.png)")


def stage_main(stage: str, argv: Optional[List[str]] = None) -> None:
    """Command line of one stage (``offline``, ``online``, ``trajectories``) or of the whole study."""
    parser = argparse.ArgumentParser(description=f"VDP study: {stage}")
    parser.add_argument("--config", default="config/vdp_full.yaml", help="study config (default vdp_full.yaml)")
    parser.add_argument("--trials", type=int, help="override the stage's trial count")
    parser.add_argument("--no-exploration", action="store_true", help="online: the thesis's run without respawns")
    parser.add_argument("--checkpoint", help="trajectories: the network to drive with")
    args = parser.parse_args(argv)
    study = load_study(args.config)
    if stage == "all":
        print_summary(study, run(study))
        return
    if stage == "evaluate":
        started = time.monotonic()
        runs, record = collected_runs(study)
        print_summary(study, evaluate_and_plot(study, prepare_data(study), runs, record, started, alone=True))
        return
    data = prepare_data(study)
    session = RosSession(os.path.join(study.path(study.work_dir), "ros"))
    try:
        if stage == "offline":
            if args.trials is not None:
                study.offline.trials = args.trials
            for paths in run_offline(session, study, data):
                print(paths)
        elif stage == "bag":
            if args.trials is not None:
                study.offline_bag.trials = args.trials
            for paths in run_bag(session, study, data):
                print(paths)
        elif stage == "online":
            name = "online_no_exploration" if args.no_exploration else "online"
            if args.trials is not None:
                getattr(study, name).trials = args.trials
            for paths in run_online(session, study, data, name):
                print(paths)
        elif stage == "trajectories":
            checkpoint = args.checkpoint or os.path.join(study.path(study.work_dir), study.trajectories.network,
                                                         "trial_0", f"{'offline' if study.trajectories.network == 'offline' else 'online'}.pt")
            print(trajectories.run(session, study, checkpoint))
    finally:
        session.close()


def main(argv: Optional[List[str]] = None) -> None:
    stage_main("all", argv)


if __name__ == "__main__":
    main()

"""The reaching study end to end (``make reach``): record both data sets, train through tf_node's offline
stage, evaluate open and closed loop, write results (summary.json, figures) to ``out_dir``.

    python -m tf_node.studies.reach.run_all --config config/reach_full.yaml   # thesis sizes
    python -m tf_node.studies.reach.run_all --config config/reach_test.yaml   # tiny, in make test

Every stage is skipped when its output exists (the recorder resumes mid-way), ``--force`` redoes training and
evaluation. The wall time of each stage goes into summary.json (``stage_seconds``).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import sys
import threading
import time
from typing import Dict

import numpy as np
import yaml

from . import dagger
from . import dataset as ds
from .evaluate import closed_loop, open_loop
from .plots import closed_loop_plots, loss_plot
from .train import train

DEFAULTS = {"node_config": "reach_node.yaml", "data_dir": "../data/reach", "out_dir": "../results/reach",
            "trajectories": 2300, "per_shard": 100, "modes": ["same-start", "uniform"], "seed": 0, "recorder": "ros",
            "image_size": 64, "inputs": "rgbd", "test_fraction": 0.3,
            "open_loop": {"mode": "same-start", "epochs": 15, "residual": False, "sim_spheres": 50,
                          "finetune": {"epochs": 3, "learning_rate": 1e-4},
                          "heatmap": {"nx": 10, "ny": 20, "zs": [0.25, 0.45, 0.65]}},
            "closed_loop": {"epochs": 15, "output": "goal_step", "residual": False, "episodes": 100,
                            "moving_episodes": 100, "ros_episodes": 0, "ros_moving_episodes": 0,
                            "ros_same_start_episodes": 0,
                            "timeout_s": 15.0, "step_seconds": 0.25, "max_step": 0.2,
                            "finetune": {"epochs": 2, "learning_rate": 1e-4},
                            "dagger": {"mode": "uniform", "rounds": 1, "episodes": 300, "timeout_s": 5.0,
                                       "stop_on_success": False, "epochs": 3,
                                       "learning_rates": [1e-3, 3e-4, 1e-4], "evaluate_rounds": True}}}


def load_study(path: str) -> Dict:
    with open(path) as f:
        values = yaml.safe_load(f) or {}
    from tf_node.config import merge

    study = merge(DEFAULTS, values)
    here = os.path.dirname(os.path.abspath(path))
    for key in ("node_config", "data_dir", "out_dir"):
        study[key] = os.path.normpath(os.path.join(here, study[key]))
    return study


def training_curves(training: Dict) -> Dict:
    """{label: (updates, test MSE)}; a warm-started stage (``_ft``, ``_daggerN``) continues the x axis of the
    stage it started from."""
    curves, ends = {}, {}
    for key, report in training.items():
        h = np.array(report.get("history", []))
        if not len(h):
            continue
        base = key[:-3] if key.endswith("_ft") else key.rsplit("_dagger", 1)[0] if "_dagger" in key else None
        if base and "_dagger" in key:
            r = int(key.rsplit("_dagger", 1)[1])
            base = f"{base}_dagger{r - 1}" if r > 1 else base
        offset = ends.get(base, 0.0)
        ends[key] = offset + float(h[-1, 0])
        curves[key.replace("_", " ")] = (h[:, 0] + offset, h[:, 4])
    return curves


def record_over_ros(session, mode_dir: str, config: "ds.RecorderConfig") -> Dict:
    """Record (or resume) one data-set mode over ROS (:mod:`.ros_recorder`) against the bullet node's UR10
    world, started paused (``ur10_world.launch paused:=true``) on the study's private master."""
    from .ros_recorder import RosUr10

    if ds.recorded_trajectories(mode_dir, config.trajectories_per_shard) >= config.trajectories:
        return ds.record(mode_dir, config)  # complete: only the summary (no world needed)
    with session.launch("ur10_world.launch", {"paused": True}, f"record_{config.mode}.log"):
        world = RosUr10()
        try:
            return ds.record(mode_dir, config, world=world)
        finally:
            world.close()


def closed_loop_over_ros(session, checkpoint: str, episodes: int, seed: int, timeout_s: float, out: str,
                         moving: bool = False) -> Dict:
    """The closed loop over ROS (:mod:`.ros_eval`): ``reach_eval_ros.launch`` on the study's private master,
    until its evaluator ends the launch; returns the results without the episode list."""
    from tf_node.studies.vdp.launcher import wait_until

    if os.path.exists(out):
        os.remove(out)
    args = {"checkpoint": os.path.abspath(checkpoint), "episodes": episodes, "seed": seed, "timeout_s": timeout_s,
            "out": os.path.abspath(out), "moving": moving}
    log = os.path.splitext(os.path.basename(out))[0] + ".log"
    with session.launch("reach_eval_ros.launch", args, log) as running:
        wait_until(lambda: not running.alive(), episodes * (timeout_s + 5) + 120, "the evaluation over ROS")
    if not os.path.isfile(out):
        raise RuntimeError(f"the evaluation over ROS wrote no results; see {running.log_path}")
    with open(out) as stream:
        result = json.load(stream)
    result.pop("episode_results", None)
    return result


def main(argv=None) -> Dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True)
    parser.add_argument("--force", action="store_true", help="redo export, training and evaluation")
    parser.add_argument("--stages", default="record,train,dagger,open,closed")
    args = parser.parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        # kill / a CI timeout: unwind like Ctrl-C, so the private roscore and the launched nodes are stopped
        signal.signal(signal.SIGTERM, lambda *_: sys.exit(128 + signal.SIGTERM))
    with contextlib.ExitStack() as stack:
        return _study(args, stack)


def _study(args, stack: contextlib.ExitStack) -> Dict:
    # one torch thread, as the node config's model.threads: on the 2 shared cores a multi-threaded torch made the
    # single-image inference of DAgger and the evaluation several times slower
    import torch

    torch.set_num_threads(1)
    study = load_study(args.config)
    stages = set(args.stages.split(","))
    out_dir, data_dir = study["out_dir"], study["data_dir"]
    os.makedirs(out_dir, exist_ok=True)
    summary_path = os.path.join(out_dir, "summary.json")
    summary: Dict = {}
    if os.path.isfile(summary_path):
        with open(summary_path) as f:
            summary = json.load(f)
    timing = summary.setdefault("stage_seconds", {})
    summary["config"] = os.path.relpath(os.path.abspath(args.config))
    study_started = time.monotonic()
    if study["recorder"] not in ("ros", "direct"):
        raise ValueError(f"{args.config}: recorder must be ros (over ROS against the bullet node) or direct "
                         f"(the same simulation, ROS-free, about 3 times faster), got {study['recorder']!r}")
    sessions = []

    def ros_session():
        """The study's one private master (a user's roscore is never touched), started when a stage needs it;
        one per process, since this process's rospy node lives as long as it."""
        if not sessions:
            from tf_node.studies.vdp.launcher import RosSession

            sessions.append(stack.enter_context(RosSession(os.path.join(data_dir, "ros"), node_name="reach_study")))
        return sessions[0]

    def save():
        timing["total_this_run"] = round(time.monotonic() - study_started, 1)
        with open(summary_path, "w") as f:
            json.dump(summary, f, indent=2)

    with open(study["node_config"]) as f:
        params = (yaml.safe_load(f).get("transfer", {}) or {}).get("params", {})
    cl = study["closed_loop"]
    if study["inputs"] not in ("rgb", "rgbd"):
        raise ValueError(f"{args.config}: inputs must be rgb (the thesis's colour camera) or rgbd, "
                         f"got {study['inputs']!r}")
    use_depth = study["inputs"] == "rgbd"
    params = dict(params, image_size=study["image_size"], step_seconds=cl["step_seconds"], depth=use_depth)
    size = study["image_size"]
    max_step = float(cl["max_step"])
    if cl["output"] not in ("goal_step", "step"):
        raise ValueError(f"{args.config}: closed_loop.output must be goal_step (the net estimates the goal, a fixed "
                         f"layer steps toward it) or step (the net predicts the step), got {cl['output']!r}")
    goal_step = cl["output"] == "goal_step"
    # closed-loop training target: the goal joints (goal_step: the net's goal estimate is supervised) or the step
    cl_target = "goal" if goal_step else "step"
    cl_residual = bool(cl["residual"]) and not goal_step
    # the closed-loop nets' files are named by their output, so that a data dir made with the other output is
    # not taken for this one's finished stages (checkpoints, DAgger rounds collected by the other net)
    cl_name = "goalstep" if goal_step else "step"
    overrides = {"model": {"input_shapes": [[4 if use_depth else 3, size, size], [6]]}, "transfer": {"params": params}}
    from tf_node.config import merge

    open_overrides = merge(overrides, {"model": {"kwargs": {"goal_step": 0.0}}})
    closed_overrides = merge(overrides, {"model": {"kwargs": {"goal_step": max_step if goal_step else 0.0}}})
    step_text = f"<= {max_step} rad per {cl['step_seconds']} s (planner.bounded_step)"
    summary["labels"] = {"open_loop": "goal joints (IK of the sphere, seeded from home)",
                         "closed_loop": (f"next waypoint = a fixed bounded step {step_text} toward the net's goal "
                                         f"estimate; trained on the goal joints" if goal_step else
                                         f"bounded step toward the goal joints, {step_text}"),
                         "closed_loop_output": cl["output"],
                         "image_size": size, "inputs": study["inputs"]}
    ol = study["open_loop"]
    om = ol["mode"]

    def files(mode, target):
        return tuple(os.path.join(data_dir, mode, f"{target}_{part}.npz") for part in ("train", "test"))

    datasets = summary.setdefault("datasets", {})
    for mode in study["modes"]:
        mode_dir = os.path.join(data_dir, mode)
        if "record" in stages:
            t = time.monotonic()
            config = ds.RecorderConfig(mode=mode, trajectories=study["trajectories"],
                                       seed=study["seed"] + (0 if mode == "same-start" else 1),
                                       trajectories_per_shard=study["per_shard"])
            s = record_over_ros(ros_session(), mode_dir, config) if study["recorder"] == "ros" else \
                ds.record(mode_dir, config)
            s["recorder"] = study["recorder"]
            datasets[mode] = s
            timing[f"record_{mode}"] = round(time.monotonic() - t, 1)
            save()
        targets = sorted({cl_target} | ({"goal"} if mode == om else set()))
        data = None
        for target in targets:
            tr, te = files(mode, target)
            if not (os.path.isfile(tr) and os.path.isfile(te)) or args.force:
                t = time.monotonic()
                data = data if data is not None else ds.read(mode_dir)
                ds.export_offline(data, target, size, tr, te, study["test_fraction"], study["seed"], max_step,
                                  use_depth=use_depth)
                timing[f"export_{mode}_{target}"] = round(time.monotonic() - t, 1)
        del data
    # open loop: optionally more spheres for training from the other mode's recording (its own seed, so no sphere
    # of the open-loop test split is in it); the test file stays the open-loop mode's held-out 30 %
    extra_modes = [m for m in ol.get("extra_train_modes", []) if m != om and m in study["modes"]]
    open_train = None
    if extra_modes:
        open_train = os.path.join(data_dir, om, "goal_plus_train.npz")
        if not os.path.isfile(open_train) or args.force:
            t = time.monotonic()
            extra = [ds.read(os.path.join(data_dir, m)) for m in extra_modes]
            extra = ds.concat(extra)
            counts = ds.export_offline(ds.read(os.path.join(data_dir, om)), "goal", size, open_train,
                                       open_train + ".test-unused.npz", study["test_fraction"], study["seed"],
                                       max_step, extra_train=extra, use_depth=use_depth)
            os.remove(open_train + ".test-unused.npz")
            summary["open_loop_training_samples"] = {"train": counts["train"], "extra_modes": extra_modes}
            timing["export_open_plus"] = round(time.monotonic() - t, 1)
            del extra
    summary["dataset"] = {"mode": om, "trajectories": datasets.get(om, {}).get("trajectories"),
                          "samples": datasets.get(om, {}).get("samples")}
    training = summary.setdefault("training", {})

    def run_train(key, mode, target, ckpt, epochs, residual, loop, train_npz=None, init=None, lr=None):
        if "train" in stages and (args.force or not os.path.isfile(ckpt) or key not in training):
            t = time.monotonic()
            tr, te = files(mode, target)
            o = open_overrides if loop == "open" else closed_overrides
            o = o if lr is None else dict(o, learners={"learning_rate": float(lr)})
            report = train(study["node_config"], train_npz or tr, te, ckpt,
                           os.path.join(os.path.dirname(ckpt), f"{key}_offline.csv"), epochs, residual, loop,
                           o, init_checkpoint=init)
            report["learning_rate"] = lr
            training[key] = report
            timing[f"train_{key}"] = round(time.monotonic() - t, 1)
            save()

    def finetuned(key, mode, target, ckpt, spec, residual, loop, train_npz=None):
        """A second offline stage at a lower learning rate, warm-started (a step schedule); returns its ckpt."""
        if not spec or not spec.get("epochs"):
            return ckpt
        out = ckpt[:-3] + "_ft.pt"
        run_train(f"{key}_ft", mode, target, out, spec["epochs"], residual, loop, train_npz, init=ckpt,
                  lr=spec["learning_rate"])
        return out if os.path.isfile(out) else ckpt

    open_ckpt = os.path.join(data_dir, om, "goal.pt")
    run_train(f"open_{om}", om, "goal", open_ckpt, ol["epochs"], ol["residual"], "open", train_npz=open_train)
    open_ckpt = finetuned(f"open_{om}", om, "goal", open_ckpt, ol.get("finetune"), ol["residual"], "open",
                          open_train)
    final = {}
    for m in study["modes"]:
        final[m] = os.path.join(data_dir, m, f"{cl_name}.pt")
        run_train(f"closed_{m}", m, cl_target, final[m], cl["epochs"], cl_residual, "closed")
        if m != cl["dagger"]["mode"] or not cl["dagger"]["rounds"]:
            final[m] = finetuned(f"closed_{m}", m, cl_target, final[m], cl.get("finetune"), cl_residual, "closed")

    # DAgger: the net's own closed-loop visits, labelled by the planner, aggregated, retrained (warm start)
    dg = cl["dagger"]
    dm = dg["mode"]
    dagger_keys = []
    if dg["rounds"] > 0 and dm in study["modes"]:
        summary.setdefault("dagger", {})
        extra = []
        for r in range(int(dg["rounds"])):
            key = f"closed_{dm}_dagger{r + 1}"
            ckpt = os.path.join(data_dir, dm, f"{cl_name}_dagger{r + 1}.pt")
            round_dir = os.path.join(data_dir, dm, f"dagger{r + 1}" if cl_name == "step" else f"{cl_name}_dagger{r + 1}")
            if "dagger" in stages and (args.force or not os.path.isfile(os.path.join(round_dir, "shard_00000.npz"))):
                t = time.monotonic()
                summary["dagger"][f"round{r + 1}"] = dagger.collect(
                    final[dm], params, round_dir, int(dg["episodes"]), study["seed"] + 300 + r, r,
                    float(dg["timeout_s"]), max_step, stop_on_success=bool(dg["stop_on_success"]))
                timing[f"dagger_collect{r + 1}"] = round(time.monotonic() - t, 1)
                save()
            if not os.path.isfile(os.path.join(round_dir, "shard_00000.npz")):
                break
            extra.append(ds.read(round_dir))
            agg = os.path.join(data_dir, dm, f"{cl_name}_dagger{r + 1}_train.npz")
            if "train" in stages and (args.force or not os.path.isfile(ckpt) or key not in training):
                t = time.monotonic()
                recorded = ds.read(os.path.join(data_dir, dm))
                extra_all = ds.concat(extra)
                counts = ds.export_offline(recorded, cl_target, size, agg, agg + ".test-unused.npz",
                                           study["test_fraction"], study["seed"], max_step, extra_train=extra_all,
                                           use_depth=use_depth)
                os.remove(agg + ".test-unused.npz")
                del recorded, extra_all
                summary["dagger"][f"round{r + 1}"]["aggregated_train_samples"] = counts["train"]
                timing[f"export_dagger{r + 1}"] = round(time.monotonic() - t, 1)
            lrs = dg.get("learning_rates") or [None]
            run_train(key, dm, cl_target, ckpt, dg["epochs"], cl_residual, "closed", train_npz=agg, init=final[dm],
                      lr=lrs[min(r, len(lrs) - 1)])
            if os.path.isfile(ckpt):
                dagger_keys.append((f"{dm}_before_dagger{r + 1}", final[dm]))
                final[dm] = ckpt
        summary["dagger"]["final_checkpoint"] = os.path.relpath(final[dm])
    # One name for the net the closed loop ends with, whatever the number of rounds (launch files use it).
    for m in study["modes"]:
        if os.path.isfile(final[m]):
            stable = os.path.join(data_dir, m, "closed_final.pt")
            shutil.copyfile(final[m], stable + ".tmp")
            os.replace(stable + ".tmp", stable)

    curves = training_curves(training)
    if curves:
        loss_plot(os.path.join(out_dir, "test_mse.png"), curves)
    if "open" in stages:
        t = time.monotonic()
        summary["open_loop"] = open_loop(open_ckpt, files(om, "goal")[1], params, ol["heatmap"],
                                         ol["sim_spheres"], study["seed"], out_dir)
        summary["open_loop"]["mode"] = om
        timing["evaluate_open_loop"] = round(time.monotonic() - t, 1)
        save()
    if "closed" in stages:
        summary["closed_loop"] = {}
        all_traces = {}
        runs = [(m, final[m], "uniform", False, cl["episodes"], study["seed"] + 100) for m in study["modes"]]
        if dg.get("evaluate_rounds", True):
            runs += [(name, path, "uniform", False, cl["episodes"], study["seed"] + 100) for name, path in dagger_keys]
        if "same-start" in study["modes"]:
            # the thesis's own condition: the same-start net started from the one pose it was trained from
            runs.append(("same-start_from_home", final["same-start"], "same-start", False, cl["episodes"],
                         study["seed"] + 100))
        m = "uniform" if "uniform" in study["modes"] else study["modes"][0]
        runs.append(("moving_sphere", final[m], "uniform", True, cl["moving_episodes"], study["seed"] + 200))
        for name, path, start, moving, episodes, seed in runs:
            t = time.monotonic()
            traces = []
            result = closed_loop(path, params, episodes, seed, cl["timeout_s"], moving=moving, start_mode=start,
                                 traces=traces)
            result["checkpoint"] = os.path.relpath(path)
            all_traces[name] = traces
            if moving:
                result["dataset_mode"] = m
                summary["moving_sphere"] = result
            else:
                summary["closed_loop"][name] = result
            timing[f"evaluate_closed_{name}"] = round(time.monotonic() - t, 1)
            save()
        closed_loop_plots(out_dir, summary, all_traces)
    # The closed loop over ROS: (summary key and results file, episodes key, data-set mode, seed offset: the
    # ROS-free evaluation's spheres, moving, stage_seconds key). The same-start net's episodes mostly run to the
    # timeout (~20 min for 100).
    over_ros = [("closed_loop_ros", "ros_episodes", dm, 100, False, "evaluate_closed_over_ros"),
                ("closed_loop_ros_same_start", "ros_same_start_episodes", "same-start", 100, False,
                 "evaluate_closed_same-start_over_ros"),
                ("moving_sphere_ros", "ros_moving_episodes", dm, 200, True, "evaluate_moving_over_ros")]
    for key, count, mode, offset, moving, timing_key in over_ros:
        if "closed" not in stages or int(cl.get(count, 0)) <= 0 or mode not in final:
            continue
        t = time.monotonic()
        summary[key] = closed_loop_over_ros(ros_session(), final[mode], int(cl[count]), study["seed"] + offset,
                                            float(cl["timeout_s"]), os.path.join(out_dir, f"{key}.json"),
                                            moving=moving)
        summary[key]["checkpoint"] = os.path.relpath(final[mode])
        timing[timing_key] = round(time.monotonic() - t, 1)
        save()
    save()
    print(json.dumps({k: summary.get(k) for k in ("dataset", "open_loop", "closed_loop", "moving_sphere",
                                                  "dagger", "stage_seconds")}, indent=2))
    return summary


if __name__ == "__main__":
    main()

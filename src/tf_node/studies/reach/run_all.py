"""The reaching study end to end (``make reach``): record both data sets, train through tf_node's offline
stage, evaluate open and closed loop, write results (summary.json, figures) to ``out_dir``.

    python -m tf_node.studies.reach.run_all --config config/reach_full.yaml   # thesis sizes
    python -m tf_node.studies.reach.run_all --config config/reach_test.yaml   # tiny, in make test

Every stage is skipped when its output exists (the recorder resumes mid-way), ``--force`` redoes training and
evaluation. The wall time of each stage goes into summary.json (``stage_seconds``).
"""
from __future__ import annotations

import argparse
import json
import os
import time
from typing import Dict

import numpy as np
import yaml

from . import dataset as ds
from .evaluate import closed_loop, open_loop
from .plots import loss_plot
from .train import train

DEFAULTS = {"node_config": "reach_node.yaml", "data_dir": "../data/reach", "out_dir": "../results/reach",
            "trajectories": 2300, "per_shard": 100, "modes": ["same-start", "uniform"], "seed": 0,
            "image_size": 48, "test_fraction": 0.3,
            "open_loop": {"mode": "same-start", "epochs": 15, "residual": False, "sim_spheres": 50,
                          "heatmap": {"nx": 10, "ny": 20, "zs": [0.25, 0.45, 0.65]}},
            "closed_loop": {"epochs": 15, "residual": True, "episodes": 100, "moving_episodes": 100,
                            "timeout_s": 15.0, "step_seconds": 0.25}}


def load_study(path: str) -> Dict:
    with open(path) as f:
        values = yaml.safe_load(f) or {}
    from tf_node.config import merge

    study = merge(DEFAULTS, values)
    here = os.path.dirname(os.path.abspath(path))
    for key in ("node_config", "data_dir", "out_dir"):
        study[key] = os.path.normpath(os.path.join(here, study[key]))
    return study


def main(argv=None) -> Dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", required=True)
    parser.add_argument("--force", action="store_true", help="redo training and evaluation")
    parser.add_argument("--stages", default="record,train,open,closed")
    args = parser.parse_args(argv)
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

    def save():
        with open(summary_path, "w") as f:
            json.dump(summary, f, indent=2)

    with open(study["node_config"]) as f:
        params = (yaml.safe_load(f).get("transfer", {}) or {}).get("params", {})
    params = dict(params, image_size=study["image_size"], step_seconds=study["closed_loop"]["step_seconds"])
    size = study["image_size"]
    overrides = {"model": {"input_shapes": [[3, size, size], [6]]}, "transfer": {"params": params}}

    datasets = summary.setdefault("datasets", {})
    for mode in study["modes"]:
        mode_dir = os.path.join(data_dir, mode)
        if "record" in stages:
            t = time.monotonic()
            s = ds.record(mode_dir, ds.RecorderConfig(mode=mode, trajectories=study["trajectories"],
                                                      seed=study["seed"] + (0 if mode == "same-start" else 1),
                                                      trajectories_per_shard=study["per_shard"]))
            datasets[mode] = s
            timing[f"record_{mode}"] = round(time.monotonic() - t, 1)
            save()
        for target in ("goal", "next"):
            tr, te = (os.path.join(mode_dir, f"{target}_{part}.npz") for part in ("train", "test"))
            if not (os.path.isfile(tr) and os.path.isfile(te)) or args.force:
                t = time.monotonic()
                ds.export_offline(ds.read(mode_dir), target, size, tr, te, study["test_fraction"], study["seed"])
                timing[f"export_{mode}_{target}"] = round(time.monotonic() - t, 1)
    ol = study["open_loop"]
    mode = ol["mode"]
    summary["dataset"] = {"mode": mode, "trajectories": datasets.get(mode, {}).get("trajectories"),
                          "samples": datasets.get(mode, {}).get("samples")}
    runs = [("open", mode, "goal", ol["epochs"], ol["residual"])]
    runs += [("closed", m, "next", study["closed_loop"]["epochs"], study["closed_loop"]["residual"])
             for m in study["modes"]]
    training = summary.setdefault("training", {})
    curves = {}
    for loop, m, target, epochs, residual in runs:
        mode_dir = os.path.join(data_dir, m)
        ckpt = os.path.join(mode_dir, f"{target}.pt")
        key = f"{loop}_{m}"
        if "train" in stages and (args.force or not os.path.isfile(ckpt) or key not in training):
            t = time.monotonic()
            report = train(study["node_config"], os.path.join(mode_dir, f"{target}_train.npz"),
                           os.path.join(mode_dir, f"{target}_test.npz"), ckpt,
                           os.path.join(mode_dir, f"{target}_offline.csv"), epochs, residual, loop, overrides)
            training[key] = report
            timing[f"train_{key}"] = round(time.monotonic() - t, 1)
            save()
        if key in training:
            h = np.array(training[key]["history"])
            if len(h):
                curves[f"{loop} loop, {m}"] = (h[:, 0], h[:, 4])
    if curves:
        loss_plot(os.path.join(out_dir, "test_mse.png"), curves)
    if "open" in stages:
        t = time.monotonic()
        summary["open_loop"] = open_loop(os.path.join(data_dir, mode, "goal.pt"),
                                         os.path.join(data_dir, mode, "goal_test.npz"), params, ol["heatmap"],
                                         ol["sim_spheres"], study["seed"], out_dir)
        summary["open_loop"]["mode"] = mode
        timing["evaluate_open_loop"] = round(time.monotonic() - t, 1)
        save()
    if "closed" in stages:
        cl = study["closed_loop"]
        summary.setdefault("closed_loop", {})
        for m in study["modes"]:
            t = time.monotonic()
            summary["closed_loop"][m] = closed_loop(os.path.join(data_dir, m, "next.pt"), params, cl["episodes"],
                                                    study["seed"] + 100, cl["timeout_s"])
            timing[f"evaluate_closed_{m}"] = round(time.monotonic() - t, 1)
            save()
        if "same-start" in study["modes"]:
            # the thesis's own condition: the same-start net started from the one pose it was trained from
            t = time.monotonic()
            summary["closed_loop"]["same-start_from_home"] = closed_loop(
                os.path.join(data_dir, "same-start", "next.pt"), params, cl["episodes"], study["seed"] + 100,
                cl["timeout_s"], start_mode="same-start")
            timing["evaluate_closed_same-start_from_home"] = round(time.monotonic() - t, 1)
            save()
        m = "uniform" if "uniform" in study["modes"] else study["modes"][0]
        t = time.monotonic()
        summary["moving_sphere"] = closed_loop(os.path.join(data_dir, m, "next.pt"), params, cl["moving_episodes"],
                                               study["seed"] + 200, cl["timeout_s"], moving=True)
        summary["moving_sphere"]["dataset_mode"] = m
        timing["evaluate_moving"] = round(time.monotonic() - t, 1)
        save()
    print(json.dumps({k: summary.get(k) for k in ("dataset", "open_loop", "closed_loop", "moving_sphere",
                                                  "stage_seconds")}, indent=2))
    return summary


if __name__ == "__main__":
    main()

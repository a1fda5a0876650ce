"""The tiny version of case study 3 (make rl's code on config/rl_test.yaml): tf_node over ROS and SB3 each
run a few hundred steps of the UR10 task with TD3 and with SAC, and the summary has the keys the issue names. No learning or
speed assertions: rl_small.test checks learning over ROS, test_rl_system the rules through the system."""
import json
import os
import shutil
import subprocess
import sys

import pytest
import torch
import yaml

from tf_node.studies.rl.report import steps_to
from tf_node.studies.rl.study import PACKAGE_DIR

KEYS = {"algorithm", "seeds", "env_steps", "final_success_rate_mean", "final_success_rate_std",
        "steps_to_80pct_success_median", "wall_s_per_1k_env_steps", "lowest_after_80pct_per_seed",
        "final_success_rate_worst", "worst_seed_below_mean"}


def test_steps_to_finds_the_first_point_at_the_rate():
    curve = [{"env_steps": 100, "success_rate": 0.5}, {"env_steps": 200, "success_rate": 0.85},
             {"env_steps": 300, "success_rate": 0.7}]
    assert steps_to(curve) == 200 and steps_to(curve, 0.9) is None


@pytest.mark.long
@pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (run through tools/run.sh)")
def test_tiny_study_writes_the_summary(tmp_path):
    with open(f"{PACKAGE_DIR}/config/rl_test.yaml") as stream:
        study = yaml.safe_load(stream)
    study["work_dir"], study["results_dir"] = str(tmp_path / "work"), str(tmp_path / "results")
    config = tmp_path / "rl_test.yaml"
    config.write_text(yaml.safe_dump(study))
    scratch = tmp_path / "tmp"  # the run's temporary folder: SB3's logger must leave nothing there
    scratch.mkdir()
    subprocess.run([sys.executable, "-m", "tf_node.studies.rl.run_all", "--config", str(config)], check=True,
                   timeout=600, env=dict(os.environ, TMPDIR=str(scratch)))
    assert not list(scratch.glob("SB3-*"))
    summary = json.loads((tmp_path / "results" / "summary.json").read_text())
    task = summary["tasks"]["ur10_reach"]
    assert task["algorithms"] == ["td3", "sac"]
    for algorithm in ("td3", "sac"):
        for framework in ("ours", "sb3"):
            entry = task[algorithm][framework]
            assert KEYS <= set(entry), (algorithm, framework)
            assert entry["algorithm"] == algorithm and entry["env_steps"] == 600
            run = entry["runs"][0]
            assert run["curve"] and run["final"]["episodes"] == 5
            # One update per step beyond learning_starts, never more; fewer only if a loaded machine made the
            # actors' rate limiter give up waiting (max_wait_s), so the lower bound is loose.
            assert 0.5 <= run["gradient_steps"] / max(1, run["env_steps"] - 200) <= 1.1, (algorithm, framework)
        assert set(task[algorithm]["comparison"]) == {"steps_to_80pct_ratio_ours_over_sb3",
                                                      "wall_per_1k_ratio_ours_over_sb3"}
    # tf_node ran SAC: its checkpoint holds SAC's temperature beside the policy
    sac_checkpoint = torch.load(tmp_path / "work" / "ur10_reach" / "sac" / "ours_seed0" / "final.pt", weights_only=True)
    assert sac_checkpoint["algorithm"] == "sac" and "log_alpha" in sac_checkpoint["networks"]
    tables = (tmp_path / "results" / "summary.md").read_text()
    assert "(TD3, 1 seed each)" in tables and "(SAC, 1 seed each)" in tables
    figure = tmp_path / "results" / "ur10_reach.png"
    assert figure.stat().st_size > 10000
    figure.unlink()  # the figures again from the summary alone (a committed run's, after a plot change)
    subprocess.run([sys.executable, "-m", "tf_node.studies.rl.plots", str(tmp_path / "results" / "summary.json")],
                   check=True, timeout=120)
    assert figure.stat().st_size > 10000

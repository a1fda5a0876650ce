"""The tiny version of case study 3 (make rl's code on config/rl_test.yaml): tf_node over ROS and SB3 each
run a few hundred steps of the UR10 task, and the summary has the keys the issue names. No learning or
speed assertions: rl_small.test checks learning over ROS, test_rl_system the rules through the system."""
import json
import os
import shutil
import subprocess
import sys

import pytest
import yaml

from tf_node.studies.rl.run_all import steps_to
from tf_node.studies.rl.study import PACKAGE_DIR

KEYS = {"algorithm", "seeds", "env_steps", "final_success_rate_mean", "final_success_rate_std",
        "steps_to_80pct_success_median", "wall_s_per_1k_env_steps"}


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
    for framework in ("ours", "sb3"):
        assert KEYS <= set(task[framework]), framework
        assert task[framework]["env_steps"] == 600
        run = task[framework]["runs"][0]
        assert run["curve"] and run["final"]["episodes"] == 5
        # One update per step beyond learning_starts, never more; fewer only if a loaded machine made the
        # actors' rate limiter give up waiting (max_wait_s), so the lower bound is loose.
        assert 0.5 <= run["gradient_steps"] / max(1, run["env_steps"] - 200) <= 1.1
    figure = tmp_path / "results" / "ur10_reach.png"
    assert figure.stat().st_size > 10000
    figure.unlink()  # the figures again from the summary alone (a committed run's, after a plot change)
    subprocess.run([sys.executable, "-m", "tf_node.studies.rl.plots", str(tmp_path / "results" / "summary.json")],
                   check=True, timeout=120)
    assert figure.stat().st_size > 10000

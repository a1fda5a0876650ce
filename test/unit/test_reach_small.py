"""The small variant of the reaching study, end to end (record, offline stage, open and closed loop), ROS-free."""
import json
import os

import yaml

from tf_node.studies.reach import run_all

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG_DIR = os.path.join(HERE, "..", "..", "config")


def test_reach_small_end_to_end(tmp_path):
    with open(os.path.join(CONFIG_DIR, "reach_test.yaml")) as f:
        study = yaml.safe_load(f)
    study.update(node_config=os.path.join(os.path.abspath(CONFIG_DIR), "reach_node.yaml"),
                 data_dir=str(tmp_path / "data"), out_dir=str(tmp_path / "results"), trajectories=8, per_shard=4)
    study["open_loop"].update(sim_spheres=1, heatmap={"nx": 2, "ny": 2, "zs": [0.25, 0.45, 0.65]})
    study["closed_loop"].update(episodes=1, moving_episodes=1, timeout_s=1.0,
                                dagger={"rounds": 1, "episodes": 1, "timeout_s": 0.5, "epochs": 0.2})
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study))
    run_all.main(["--config", str(path)])
    with open(tmp_path / "results" / "summary.json") as f:
        summary = json.load(f)
    assert summary["dataset"]["mode"] == "same-start" and summary["dataset"]["trajectories"] == 8
    for key in ("test_joint_mse", "cartesian_error_cm_mean", "cartesian_error_cm_p95", "sim_reach_error_cm_mean"):
        assert summary["open_loop"][key] >= 0
    assert set(summary["closed_loop"]) == {"same-start", "uniform", "uniform_before_dagger1", "same-start_from_home"}
    assert summary["labels"]["closed_loop_output"] == "goal_step"
    assert summary["closed_loop"]["uniform"]["checkpoint"].endswith("goalstep_dagger1.pt")
    assert (tmp_path / "data" / "uniform" / "closed_final.pt").read_bytes() == \
        (tmp_path / "data" / "uniform" / "goalstep_dagger1.pt").read_bytes()
    assert summary["dagger"]["round1"]["samples"] >= 1
    assert 0 <= summary["moving_sphere"]["success_rate"] <= 1
    for name in ("test_mse.png", "open_loop_heatmaps.png", "closed_loop.png"):
        assert os.path.isfile(tmp_path / "results" / name)

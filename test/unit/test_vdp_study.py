"""The VDP study's ROS-free pieces: respawn schedules, study configs, per-trial node configs, evaluation."""
import math
import os

import numpy as np
import pytest
import yaml

from tf_node.config import load_config_file
from tf_node.studies.vdp import evaluate
from tf_node.studies.vdp.explorer import RespawnSchedule
from tf_node.studies.vdp.launcher import package_path, write_node_config
from tf_node.studies.vdp.study import load_study


def test_random_schedule_respawns_every_k_steps_inside_the_area():
    schedule = RespawnSchedule("random", every_steps=10, half_width=2.5, seed=1)
    poses = [schedule.respawn(step) for step in range(100)]
    assert [i for i, pose in enumerate(poses) if pose is not None] == list(range(0, 100, 10))
    for pose in filter(None, poses):
        assert abs(pose[0]) <= 2.5 and abs(pose[1]) <= 2.5 and -math.pi <= pose[2] <= math.pi
    again = RespawnSchedule("random", every_steps=10, seed=1)
    assert [again.respawn(s) for s in range(100)] == poses  # same seed, same poses
    assert not schedule.done(10 ** 6)


def test_starts_schedule_visits_each_start_then_finishes():
    starts = [[1.0, 2.0, 0.0], [-1.0, 0.5, 3.0]]
    schedule = RespawnSchedule("starts", starts=starts, steps_per_start=5)
    assert schedule.respawn(0) == (1.0, 2.0, 0.0) and schedule.respawn(5) == (-1.0, 0.5, 3.0)
    assert schedule.respawn(3) is None and schedule.respawn(10) is None
    assert [schedule.segment(s) for s in (0, 4, 5, 9)] == [0, 0, 1, 1]
    assert not schedule.done(9) and schedule.done(10)
    with pytest.raises(ValueError):
        RespawnSchedule("sometimes")


@pytest.mark.parametrize("name", ["vdp_full.yaml", "vdp_demo.yaml", "vdp_test.yaml"])
def test_study_configs_load(name):
    study = load_study(package_path("config", name))
    assert study.mu == 1.0 and study.mode in ("lockstep", "realtime")
    assert study.online.respawn_every_steps > 0 and study.online_no_exploration.respawn_every_steps == 0
    for path in (study.offline.node_config, study.online.node_config, study.trajectories.node_config):
        assert os.path.isfile(study.path(path))


def test_full_study_is_the_thesis_setup():
    study = load_study(package_path("config", "vdp_full.yaml"))
    assert (study.data.train, study.data.test) == (5000, 2000)
    assert study.offline.trials == study.online.trials == study.online_no_exploration.trials == 6
    assert len(study.trajectories.starts) == 4


def test_unknown_study_key_is_named(tmp_path):
    path = tmp_path / "study.yaml"
    path.write_text("online: {trails: 3}\n")
    with pytest.raises(ValueError, match="trails"):
        load_study(str(path))


@pytest.mark.parametrize("name", ["vdp_online.yaml", "vdp_offline.yaml", "vdp_drive.yaml"])
def test_node_configs_are_valid_tf_node_configs_once_copied(tmp_path, name):
    data = tmp_path / "data"
    data.mkdir()
    from tf_node.studies.vdp import dataset
    paths = dataset.make(str(data), train=20, test=10)
    checkpoint = tmp_path / "net.pt"
    checkpoint.write_bytes(b"")
    overrides = {"evaluation": {"dataset": paths["test"]}} if name == "vdp_online.yaml" else {}
    if name == "vdp_offline.yaml":
        overrides = {"offline": {"dataset": paths["train"], "test_dataset": paths["test"]}}
    if name == "vdp_drive.yaml":
        overrides = {"load_checkpoint": str(checkpoint)}
    copy = write_node_config(package_path("config", name), dict(overrides, seed=3), str(tmp_path / "node.yaml"))
    config = load_config_file(copy)
    assert config.seed == 3
    assert config.model.hidden == [50, 50, 50] and config.model.output_shape == [2]
    assert config.learners.batch_size == 5 and config.learners.learning_rate == 1e-3
    with open(copy) as stream:
        assert yaml.safe_load(stream)["transfer"]["files"] == ["vdp_husky.py"]


def test_curves_align_trials_on_their_common_updates(tmp_path):
    for i, rows in enumerate([[(100, 1.0), (200, 0.5), (300, 0.2)], [(100, 0.8), (200, 0.4), (300, 0.1), (400, 0.0)]]):
        with open(tmp_path / f"t{i}.csv", "w") as stream:
            stream.write("update,seconds,test_loss\n")
            stream.writelines(f"{u},0,{loss}\n" for u, loss in rows)
    curve = evaluate.curves([str(tmp_path / "t0.csv"), str(tmp_path / "t1.csv")], max_updates=300)
    assert curve["updates"].tolist() == [100, 200, 300]
    np.testing.assert_allclose(curve["test_loss"][:, -1], [0.2, 0.1])
    summary = evaluate.stage_summary(curve, [0.1, 0.3])
    assert summary["trials"] == 2 and summary["iterations"] == 300
    assert summary["final_test_mse_mean"] == pytest.approx(0.15)

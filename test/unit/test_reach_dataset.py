"""ROS-free unit tests of the reaching data set: recording, shard round trip, resume after a crash."""
import json
import os

import numpy as np
import pytest

from tf_node.studies.reach.dataset import (FIELDS, RecorderConfig, export_offline, inputs_from_msgs, net_input,
                                           net_inputs_from_msgs, preprocess_depth, preprocess_image, read, record,
                                           split_trajectories)


@pytest.fixture(scope="module")
def world():
    from tf_node.studies.reach.dataset import make_world

    return make_world()


def test_round_trip_and_sample_contents(tmp_path, world):
    out = str(tmp_path / "ds")
    summary = record(out, RecorderConfig(mode="same-start", trajectories=5, trajectories_per_shard=2),
                     progress=False, world=world)
    assert summary["trajectories"] == 5
    assert sorted(os.listdir(out)).count("meta.json") == 1
    assert len([f for f in os.listdir(out) if f.startswith("shard_")]) == 3
    data = read(out)
    assert set(data) == set(FIELDS)
    n = len(data["step"])
    assert all(len(data[k]) == n for k in FIELDS) and summary["samples"] == n
    assert data["image"].dtype == np.uint8 and data["image"].shape[1:] == (64, 64, 3)
    assert data["depth"].dtype == np.uint16 and data["depth"].shape[1:] == (64, 64)
    assert 500 < np.median(data["depth"]) < 5000  # millimetres: the scene lies 0.5 to 5 m from the camera
    first = data["trajectory"] == 0
    home = np.asarray(world.home)
    np.testing.assert_allclose(data["joints"][first][0], home, atol=1e-4)  # same-start: from home
    np.testing.assert_allclose(data["next_waypoint"][first][-1], data["goal_joints"][first][-1])
    np.testing.assert_allclose(data["joints"][first][1:], data["next_waypoint"][first][:-1], atol=1e-4)
    ee = world.forward_kinematics(data["goal_joints"][first][0])[0]
    np.testing.assert_allclose(ee, data["goal_position"][first][0], atol=1e-3)
    with open(os.path.join(out, "summary.json")) as f:
        assert json.load(f)["samples"] == n


def test_resume_after_crash_equals_uninterrupted(tmp_path, world):
    config = RecorderConfig(mode="uniform", trajectories=5, trajectories_per_shard=2, seed=3)
    a, b = str(tmp_path / "a"), str(tmp_path / "b")
    record(a, config, progress=False, world=world)
    with pytest.raises(RuntimeError):
        record(b, config, progress=False, world=world, crash_after=3)  # 2 in a shard, 1 pending
    assert len(os.listdir(os.path.join(b, "pending"))) == 1
    record(b, config, progress=False, world=world)
    da, db = read(a), read(b)
    for k in FIELDS:
        np.testing.assert_array_equal(da[k], db[k])


def test_mode_mismatch_refused(tmp_path, world):
    out = str(tmp_path / "m")
    record(out, RecorderConfig(mode="same-start", trajectories=1), progress=False, world=world)
    with pytest.raises(ValueError):
        record(out, RecorderConfig(mode="uniform", trajectories=1), progress=False, world=world)


def test_format_1_data_set_refused_for_recording(tmp_path, world):
    out = str(tmp_path / "old")
    record(out, RecorderConfig(mode="same-start", trajectories=1), progress=False, world=world)
    with open(os.path.join(out, "meta.json")) as f:
        meta = json.load(f)
    meta["format"] = 1
    with open(os.path.join(out, "meta.json"), "w") as f:
        json.dump(meta, f)
    with pytest.raises(ValueError, match="format=1"):
        record(out, RecorderConfig(mode="same-start", trajectories=2), progress=False, world=world)


def test_depth_input_and_missing_depth(tmp_path):
    d = preprocess_depth(np.array([[0.1, 1.5], [np.nan, 9.0]], np.float32), 2)
    assert d.shape == (1, 2, 2) and d.dtype == np.float32
    np.testing.assert_allclose(d[0], [[-2.0, 0.0], [3.0, 3.0]])  # clipped to 0.5..3 m, (d - 1.5) / 0.5
    rgb = np.zeros((64, 64, 3), np.uint8)
    assert net_input(rgb, np.full((64, 64), 1500, np.uint16), 64, True).shape == (4, 64, 64)
    assert net_input(rgb, None, 64, False).shape == (3, 64, 64)
    with pytest.raises(ValueError, match="no depth images"):
        net_input(rgb, None, 64, True)


def test_inputs_from_live_messages():
    """The live path (the study's TF, the rviz goal estimate): a bgr8 frame, 16UC1 depth in mm, joints in
    another order than the arm's."""
    from types import SimpleNamespace

    rgb = np.random.default_rng(0).integers(0, 255, (8, 8, 3), dtype=np.uint8)
    image = SimpleNamespace(encoding="bgr8", height=8, width=8, step=24, data=rgb[:, :, ::-1].tobytes())
    depth_mm = np.full((8, 8), 2000, np.uint16)
    depth = SimpleNamespace(encoding="16UC1", height=8, width=8, step=16, is_bigendian=0, data=depth_mm.tobytes())
    joints = SimpleNamespace(name=["b", "a"], position=[2.0, 1.0])
    x, positions = inputs_from_msgs(image, joints, depth, 4, True, ("a", "b"))
    assert x.shape == (4, 4, 4)
    np.testing.assert_array_equal(x[:3], preprocess_image(rgb, 4))
    np.testing.assert_allclose(x[3], 1.0)  # 2 m: (2 - 1.5) / 0.5
    np.testing.assert_array_equal(positions, [1.0, 2.0])
    x, _ = inputs_from_msgs(image, joints, None, 4, False, ("a", "b"))
    assert x.shape == (3, 4, 4)
    # the tensors the TF returns and the goal estimate feeds the net: the same arrays, once everything arrived
    params = {"image_size": 4, "depth": True}
    tensors = net_inputs_from_msgs(image, joints, depth, params, ("a", "b"))
    np.testing.assert_array_equal(tensors[0].numpy(), inputs_from_msgs(image, joints, depth, 4, True, ("a", "b"))[0])
    np.testing.assert_array_equal(tensors[1].numpy(), positions)
    assert net_inputs_from_msgs(image, None, depth, params, ("a", "b")) is None
    assert net_inputs_from_msgs(image, joints, None, params, ("a", "b")) is None
    assert net_inputs_from_msgs(image, joints, None, {"image_size": 4}, ("a", "b"))[0].shape == (3, 4, 4)


def test_preprocess_and_export(tmp_path, world):
    x = preprocess_image(np.full((64, 64, 3), 255, np.uint8), 48)
    assert x.shape == (3, 48, 48) and x.dtype == np.float32 and np.allclose(x, 2.0)
    out = str(tmp_path / "e")
    record(out, RecorderConfig(trajectories=6), progress=False, world=world)
    data = read(out)
    counts = export_offline(data, "next", 32, str(tmp_path / "tr.npz"), str(tmp_path / "te.npz"), 0.3)
    assert counts["train"] + counts["test"] == len(data["step"])
    with np.load(tmp_path / "tr.npz") as tr, np.load(tmp_path / "te.npz") as te:
        assert tr["input_0"].shape[1:] == (3, 32, 32) and tr["target"].shape[1:] == (6,)
        assert not set(tr["trajectory"]) & set(te["trajectory"])
    export_offline(data, "goal", 64, str(tmp_path / "trd.npz"), str(tmp_path / "ted.npz"), 0.3, use_depth=True)
    with np.load(tmp_path / "trd.npz") as tr:
        assert tr["input_0"].shape[1:] == (4, 64, 64)
        np.testing.assert_allclose(tr["input_0"][:, 3].max(), 3.0)  # the far background, clipped at 3 m
    train, test = split_trajectories(np.repeat(np.arange(10), 3), 0.3, 0)
    assert test.sum() == 9 and (train ^ test).all()

"""Config keys a user sets that do nothing, and data sets a fresh clone lacks (issue #28, items 11 and 17)."""
import os
import shutil

import numpy as np
import pytest
import yaml

from tf_node.config import ConfigError, ignored_keys, load_config
from tf_node.studies.vdp import dataset
from tf_node.studies.vdp.launcher import package_path

RL = {"model": {"input_shapes": [[1]], "output_shape": [1]}}


def _warnings(algorithm):
    seen = []
    load_config(dict(RL, algorithm=algorithm), warn=seen.append)
    return seen


def test_td3_keys_under_sac_are_warned_about_by_name():
    seen = _warnings({"name": "sac", "policy_delay": 3, "target_noise": 0.3, "gamma": 0.98})
    assert len(seen) == 2
    assert any("algorithm.policy_delay" in w and "sac does not use it" in w for w in seen)
    assert any("algorithm.target_noise" in w for w in seen)


def test_keys_each_rule_ignores():
    assert _warnings({"name": "td3", "policy_delay": 3, "initial_temperature": 0.5}) == [
        "algorithm.initial_temperature: set, but algorithm.name td3 does not use it (SAC's); ignored"]
    assert [w.split(":")[0] for w in _warnings({"name": "ddpg", "target_noise": 0.1, "tau": 0.01})] == [
        "algorithm.target_noise"]
    assert _warnings({"name": "sac", "learn_temperature": False, "critic_hidden": [8]}) == []
    assert ignored_keys({"algorithm": {"gamma": 0.9}}) == [
        "algorithm.gamma: set, but algorithm.name supervised does not use it (the RL rules'); ignored"]


def test_the_package_configs_set_no_key_their_rule_ignores():
    for path in sorted(os.listdir(package_path("config"))):
        if path.endswith(".yaml"):
            with open(package_path("config", path)) as stream:
                values = yaml.safe_load(stream) or {}
            if isinstance(values, dict) and "algorithm" in values:
                assert ignored_keys(values) == [], path


# -- make_data: the data sets a fresh clone lacks ------------------------------------------------------------------
@pytest.fixture
def clone(tmp_path):
    """config/ of the package in a folder without data/, as on a fresh clone."""
    shutil.copytree(package_path("config"), tmp_path / "config")
    return tmp_path


@pytest.mark.parametrize("name", ["vdp_online.yaml", "vdp_offline.yaml", "remote_learner.yaml"])
def test_a_missing_vdp_data_set_is_made_on_first_use(clone, name):
    path = clone / "config" / name
    with open(path) as stream:
        values = yaml.safe_load(stream)
    with pytest.raises(ConfigError, match="file not found: .*data/vdp/"):
        load_config(values, config_dir=str(path.parent))  # a reader that makes nothing: as before
    lines = []
    config = load_config(values, config_dir=str(path.parent), make_data_log=lines.append)
    assert "missing: making it with make_data" in lines[0] and "--seed 0" in lines[0]
    made = {k: np.load(clone / "data" / "vdp" / f"{k}.npz") for k in ("train", "test")}
    expected = dataset.make(str(clone / "expected"), seed=0)  # the data set docs/vdp.md's command makes
    for key, where in expected.items():
        with np.load(where) as data:
            np.testing.assert_array_equal(made[key]["input_0"], data["input_0"])
            np.testing.assert_array_equal(made[key]["target"], data["target"])
    assert oct(os.stat(clone / "data" / "vdp" / "test.npz").st_mode & 0o777) != "0o600"
    lines.clear()
    load_config(values, config_dir=str(path.parent), make_data_log=lines.append)
    assert lines == []  # there now: nothing is made again
    assert config.make_data


def test_a_failing_make_data_names_itself(clone):
    values = {"evaluation": {"dataset": "../data/none.npz"}, "make_data": "tf_node.studies.vdp.dataset --no-such-flag"}
    with pytest.raises(ConfigError, match=r"make_data: `python -m tf_node.studies.vdp.dataset --no-such-flag` failed"):
        load_config(values, config_dir=str(clone / "config"), make_data_log=lambda line: None)


def test_a_make_data_that_makes_nothing_still_stops_the_node(clone):
    values = {"evaluation": {"dataset": "../data/none.npz"}, "make_data": "tf_node.studies.vdp.dataset --out ../x"}
    with pytest.raises(ConfigError, match="evaluation.dataset: file not found"):
        load_config(values, config_dir=str(clone / "config"), make_data_log=lambda line: None)

"""WorldConfig loading: defaults, YAML files of the package, clear errors."""
import os

import pytest
import yaml

from tf_node.sim.config import ConfigError, WorldConfig

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


@pytest.mark.parametrize("name", ["husky_world.yaml", "ur10_world.yaml"])
def test_package_yaml_files_load(name):
    with open(os.path.join(ROOT, "config", name)) as f:
        config = WorldConfig.from_dict(yaml.safe_load(f))
    assert config.world in name and config.robot_model == config.world
    assert config.control_period == pytest.approx(0.02)


@pytest.mark.parametrize("name", ["husky_world.yaml"])
def test_husky_yaml_files_carry_the_calibrated_drive(name):
    # The YAMLs spell out every husky key; a stale copy of a calibrated value would undo the calibration.
    with open(os.path.join(ROOT, "config", name)) as f:
        config = WorldConfig.from_dict(yaml.safe_load(f))
    assert config.husky == WorldConfig().husky


def test_defaults_fill_models_per_kind():
    config = WorldConfig.from_dict({"world": "ur10"})
    assert [m.name for m in config.models] == ["ground_plane", "ur10", "table", "sphere"]


@pytest.mark.parametrize("data, message", [
    ({"world": "husky", "tim_step": 0.01}, "unknown key tim_step"),
    ({"world": "ur10", "ur10": {"camera": {"widht": 3}}}, "unknown key ur10.camera.widht"),
    ({"world": "husky", "models": [{"urdf": "plane.urdf"}]}, "missing required key models[0].name"),
    ({"world": "husky", "seed": 1.5}, "seed: expected an integer"),
    ({"world": "husky", "gui": "yes"}, "gui: expected true or false"),
    ({"world": "boat"}, "world: 'boat' is not one of"),
    ({"world": "husky", "mode": "slow"}, "mode: 'slow'"),
    ({"world": "ur10", "ur10": {"home_positions": [0, 0]}}, "ur10.home_positions: expected 6 numbers"),
    ({"world": "husky", "robot_model": "car"}, "robot_model: 'car' is not among models"),
    ({"world": "husky", "husky": {"slip_velocity": 0.0}}, "husky.slip_velocity: must be > 0"),
    ({"world": "husky", "husky": {"wheel_friction": -1.0}}, "husky.wheel_friction: must be >= 0"),
    ({"world": "husky", "husky": {"chassis_com": [0.0, 0.0]}}, "husky.chassis_com: expected 3 numbers"),
])
def test_errors_name_the_key(data, message):
    with pytest.raises(ConfigError) as info:
        WorldConfig.from_dict(data)
    assert message in str(info.value)

"""WorldConfig (the classes HuskyWorld and Ur10World, make sim-bench's baseline): defaults, clear errors."""
import pytest

from tf_node.sim.config import ConfigError, WorldConfig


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

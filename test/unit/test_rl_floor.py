"""make rl-bench's module end to end on one case for a few updates, and its make rl multiple worked by hand."""
import json
import os

import pytest

from tf_node.bench import rl_floor


def test_study_cases_read_the_study_and_its_node_configs():
    cases = {case.name: case for case in rl_floor.study_cases(os.path.join(rl_floor.PACKAGE_DIR, "config",
                                                                            "rl_full.yaml"))}
    husky = cases["td3_husky_goal"]
    assert (husky.observation, husky.action, husky.hidden, husky.batch) == (5, 2, [64, 64], 128)
    assert (cases["sac_ur10_reach"].observation, cases["sac_ur10_reach"].action) == (12, 3)


def test_a_quick_run_writes_the_floor_and_the_multiple(tmp_path):
    summary = {"started": "then", "command": "make rl", "tasks": {"husky_goal": {
        "ours": {"algorithm": "td3", "wall_s_per_1k_env_steps": 4.0, "gradient_steps_per_env_step": 0.9},
        "sb3": {"algorithm": "td3", "wall_s_per_1k_env_steps": 6.0, "gradient_steps_per_env_step": 0.9}}}}
    with open(tmp_path / "summary.json", "w") as stream:
        json.dump(summary, stream)
    assert rl_floor.main(["--quick", "--cases", "td3_husky_goal", "--out", str(tmp_path),
                          "--summary", str(tmp_path / "summary.json")]) == 0
    with open(tmp_path / "floor.json") as stream:
        result = json.load(stream)
    assert os.path.getsize(tmp_path / "floor.png") > 0
    (case,) = result["cases"]
    assert set(case["ms_per_update"]) == {"ours_update", "ours_sampled", "ours_learner", "sb3"}
    assert case["ratios"]["ours_sampled/sb3"] == pytest.approx(
        case["ms_per_update"]["ours_sampled"]["median"] / case["ms_per_update"]["sb3"]["median"])
    row = result["make_rl"]["tasks"]["husky_goal"]
    floor_s = case["ms_per_update"]["ours_learner"]["median"] * 0.9  # ms x updates per step x 1,000 / 1,000
    assert row["floor_s_per_1k_env_steps"] == pytest.approx(floor_s)
    assert row["wall_over_floor"] == pytest.approx(4.0 / floor_s)
    assert result["torch_threads"] == 1 and len(result["machine"]["load_average_at_start"]) == 3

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
    summary = {"started": "then", "command": "make rl", "tasks": {"husky_goal": {"algorithms": ["td3", "sac"], "td3": {
        "ours": {"algorithm": "td3", "wall_s_per_1k_env_steps": 4.0, "gradient_steps_per_env_step": 0.9},
        "sb3": {"algorithm": "td3", "wall_s_per_1k_env_steps": 6.0, "gradient_steps_per_env_step": 0.9}},
        "sac": {"ours": {"algorithm": "sac", "wall_s_per_1k_env_steps": 5.0, "gradient_steps_per_env_step": 0.9}}}}}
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
    assert list(result["make_rl"]["tasks"]["husky_goal"]) == ["td3"]  # no sac case ran: no sac multiple
    row = result["make_rl"]["tasks"]["husky_goal"]["td3"]
    floor_s = case["ms_per_update"]["ours_learner"]["median"] * 0.9  # ms x updates per step x 1,000 / 1,000
    assert row["floor_s_per_1k_env_steps"] == pytest.approx(floor_s)
    assert row["wall_over_floor"] == pytest.approx(4.0 / floor_s)
    assert result["torch_threads"] == 1 and len(result["machine"]["load_average_at_start"]) == 3


def test_the_multiples_read_a_summary_of_before_the_algorithms_list(tmp_path):
    """summary.json as make rl wrote it when it ran TD3 only: tasks.TASK.ours directly."""
    summary = {"tasks": {"ur10_reach": {
        "ours": {"algorithm": "td3", "wall_s_per_1k_env_steps": 3.0, "gradient_steps_per_env_step": 0.5},
        "sb3": {"algorithm": "td3", "wall_s_per_1k_env_steps": 6.0, "gradient_steps_per_env_step": 0.5}}}}
    with open(tmp_path / "summary.json", "w") as stream:
        json.dump(summary, stream)
    cases = [{"name": "td3_ur10_reach", "ms_per_update": {"ours_learner": {"median": 2.0}, "sb3": {"median": 4.0}}}]
    row = rl_floor.make_rl_multiples(str(tmp_path / "summary.json"), cases)["tasks"]["ur10_reach"]["td3"]
    assert row["floor_s_per_1k_env_steps"] == pytest.approx(1.0) and row["wall_over_floor"] == pytest.approx(3.0)
    assert row["sb3_floor_s_per_1k_env_steps"] == pytest.approx(2.0)

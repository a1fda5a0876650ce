"""The RL study's config (algorithms per task) and its aggregation, worked by hand: steps to 80 %, each seed's
lowest point after it, the worst seed against the mean, summary.json's two layouts and the README's tables."""
import dataclasses
import json
import os

import pytest
import yaml

from tf_node.studies.rl import report
from tf_node.studies.rl.ours import node_overrides
from tf_node.studies.rl.study import PACKAGE_DIR, Hyper, TaskConfig, load_study
from tf_node.typed_config import ConfigError


def _study(tmp_path, tasks, **top):
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump({"seeds": [0], "tasks": tasks, **top}))
    return str(path)


def test_make_rl_runs_td3_and_sac_on_both_tasks_with_one_hyper_block():
    study = load_study(os.path.join(PACKAGE_DIR, "config", "rl_full.yaml"))
    assert set(study.tasks) == {"husky_goal", "ur10_reach"}
    for task in study.tasks.values():
        assert task.algorithms == ["td3", "sac"]
        td3, sac = task.for_algorithm("td3"), task.for_algorithm("sac")
        assert (td3.hyper.algorithm, sac.hyper.algorithm) == ("td3", "sac")
        assert (sac.hyper.hidden, sac.hyper.batch_size, sac.hyper.learning_rate, sac.hyper.learning_starts) == \
            ([64, 64], 128, 1e-3, 1000)
        assert task.hyper.algorithm == "td3"  # the copies are new: the task's own hyper is untouched


def test_the_small_study_and_the_panda_study_name_their_algorithms():
    assert load_study(os.path.join(PACKAGE_DIR, "config", "rl_test.yaml")).tasks["ur10_reach"].algorithms == \
        ["td3", "sac"]
    assert load_study(os.path.join(PACKAGE_DIR, "config", "rl_panda.yaml")).tasks["panda_reach"].algorithms == ["td3"]


def test_a_task_without_algorithms_runs_td3(tmp_path):
    assert load_study(_study(tmp_path, {"ur10_reach": {"env_steps": 100}})).tasks["ur10_reach"].algorithms == ["td3"]


@pytest.mark.parametrize("task, message", [
    ({"algorithms": ["td3", "ppo"]}, "tasks.ur10_reach.algorithms[1]: 'ppo' is not one of td3, sac"),
    ({"algorithms": ["sac", "sac"]}, "tasks.ur10_reach.algorithms[1]: 'sac' is named twice"),
    ({"algorithms": []}, "tasks.ur10_reach.algorithms: empty"),
    ({"algorithms": "td3"}, "tasks.ur10_reach.algorithms: expected a list"),
    ({"hyper": {"algorithm": "sac"}}, "tasks.ur10_reach.hyper.algorithm: the study runs a list now; write "
                                      "tasks.ur10_reach.algorithms: [sac]"),
    ({"hyper": {"learning_rat": 0.1}}, "unknown key tasks.ur10_reach.hyper.learning_rat"),
])
def test_bad_algorithms_name_the_key(tmp_path, task, message):
    with pytest.raises(ConfigError) as error:
        load_study(_study(tmp_path, {"ur10_reach": task}))
    assert message in str(error.value)


def test_unknown_tasks_and_frameworks_are_named(tmp_path):
    with pytest.raises(ConfigError, match="unknown task 'husky'"):
        load_study(_study(tmp_path, {"husky": {}}))
    with pytest.raises(ConfigError, match="unknown framework 'sb2'"):
        load_study(_study(tmp_path, {"ur10_reach": {}}, frameworks=["ours", "sb2"]))


def test_for_algorithm_refuses_one_the_task_does_not_run():
    with pytest.raises(ValueError, match="'sac' is not one of this task's algorithms"):
        TaskConfig(algorithms=["td3"]).for_algorithm("sac")


def test_tf_node_gets_the_algorithm_of_the_run():
    task = TaskConfig(algorithms=["td3", "sac"])
    td3 = node_overrides("ur10_reach", task.for_algorithm("td3"), 0, "/tmp/x")
    sac = node_overrides("ur10_reach", task.for_algorithm("sac"), 0, "/tmp/x")
    assert td3["algorithm"]["name"] == "td3" and td3["algorithm"]["policy_delay"] == 2
    assert td3["actors"]["exploration"] == [0.1, 0.2]
    # SAC samples from its own policy (exploration multiplies its std) and reads no TD3 keys
    assert sac["algorithm"]["name"] == "sac" and "policy_delay" not in sac["algorithm"]
    assert sac["actors"]["exploration"] == [1.0, 1.0]
    assert sac["learners"]["batch_size"] == td3["learners"]["batch_size"] == 128



def test_sac_temperature_keys_reach_both_frameworks_and_td3_reads_none():
    hyper = Hyper(initial_temperature=0.02, learn_temperature=False, target_entropy_per_dim=-0.5)
    task = TaskConfig(algorithms=["td3", "sac"], hyper=hyper)
    sac = node_overrides("husky_goal", task.for_algorithm("sac"), 0, "/tmp/x")["algorithm"]
    assert (sac["initial_temperature"], sac["learn_temperature"], sac["target_entropy_per_dim"]) == (0.02, False, -0.5)
    td3 = node_overrides("husky_goal", task.for_algorithm("td3"), 0, "/tmp/x")["algorithm"]
    assert not {"initial_temperature", "learn_temperature", "target_entropy_per_dim"} & set(td3)
    pytest.importorskip("stable_baselines3")
    import gymnasium
    import numpy as np
    from tf_node.studies.rl.sb3_run import build_agent

    class Box(gymnasium.Env):  # the smallest env SB3's SAC accepts: 3 observations, 2 actions
        observation_space = gymnasium.spaces.Box(-1.0, 1.0, (3,), np.float32)
        action_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)

    fixed = build_agent("husky_goal", task.for_algorithm("sac"), 0, Box())
    assert fixed.ent_coef == 0.02 and fixed.log_ent_coef is None and fixed.target_entropy == -1.0
    learned = dataclasses.replace(task, hyper=dataclasses.replace(hyper, learn_temperature=True))
    agent = build_agent("husky_goal", learned.for_algorithm("sac"), 0, Box())
    assert abs(float(agent.log_ent_coef.detach().exp()) - 0.02) < 1e-6 and agent.target_entropy == -1.0


# -- aggregation ---------------------------------------------------------------------------------------------------
def _curve(*rates, every=1000):
    return [{"env_steps": every * (i + 1), "success_rate": rate, "mean_return": rate} for i, rate in enumerate(rates)]


def _run(seed, final, curve, wall=4.0, updates=900):
    return {"seed": seed, "curve": curve, "final": {"episodes": 100, "success_rate": final, "mean_return": 2 * final},
            "env_steps": 1000, "gradient_steps": updates, "wall_s_per_1k_env_steps": wall}


def test_lowest_after_80_percent_starts_at_the_first_point_there():
    assert report.lowest_after(_curve(0.9, 0.5, 0.85, 0.95)) == 0.5  # a dip after reaching it
    assert report.lowest_after(_curve(0.1, 0.6, 0.8, 1.0)) == 0.8  # points before 80 % do not count
    assert report.lowest_after(_curve(0.1, 0.79)) is None
    assert report.lowest_after([]) is None


def test_aggregate_over_seeds_by_hand():
    runs = [_run(0, 0.90, _curve(0.2, 0.85, 0.6, 0.9), wall=4.0, updates=900),
            _run(1, 1.00, _curve(0.9, 1.0, 1.0, 1.0), wall=5.0, updates=800),
            _run(2, 0.80, _curve(0.1, 0.3, 0.9, 0.7), wall=3.0, updates=700)]
    entry = report.aggregate(TaskConfig(env_steps=1000, algorithms=["sac"]).for_algorithm("sac"), runs, "ours")
    assert entry["algorithm"] == "sac" and entry["seeds"] == [0, 1, 2] and entry["actors"] == 2
    assert entry["final_success_rate_mean"] == pytest.approx(0.9)
    assert entry["final_success_rate_std"] == pytest.approx((0.02 / 3) ** 0.5)
    assert entry["final_success_rate_worst"] == 0.8
    assert entry["worst_seed_below_mean"] == pytest.approx(0.1)
    assert entry["steps_to_80pct_success_per_seed"] == [2000, 1000, 3000]
    assert entry["steps_to_80pct_success_median"] == 2000
    assert entry["lowest_after_80pct_per_seed"] == [0.6, 0.9, 0.7]
    assert entry["wall_s_per_1k_env_steps"] == 4.0
    assert entry["gradient_steps_per_env_step"] == pytest.approx(0.8)
    assert report.aggregate(TaskConfig(), runs, "sb3")["actors"] == 1


def test_a_seed_that_never_reaches_80_percent_leaves_no_median():
    runs = [_run(0, 0.9, _curve(0.85)), _run(1, 0.5, _curve(0.5))]
    entry = report.aggregate(TaskConfig(), runs, "ours")
    assert entry["steps_to_80pct_success_per_seed"] == [1000, None]
    assert entry["steps_to_80pct_success_median"] is None
    assert entry["lowest_after_80pct_per_seed"] == [0.85, None]
    assert report.comparison({"ours": entry, "sb3": entry})["steps_to_80pct_ratio_ours_over_sb3"] is None


def test_comparison_is_ours_over_sb3():
    ours = {"steps_to_80pct_success_median": 3000, "wall_s_per_1k_env_steps": 3.0}
    sb3 = {"steps_to_80pct_success_median": 6000, "wall_s_per_1k_env_steps": 6.0}
    assert report.comparison({"ours": ours, "sb3": sb3}) == {"steps_to_80pct_ratio_ours_over_sb3": 0.5,
                                                              "wall_per_1k_ratio_ours_over_sb3": 0.5}
    assert report.comparison({"ours": ours}) == {}


def _summary():
    tasks = {}
    for name in ("husky_goal", "ur10_reach"):
        task = {"algorithms": ["td3", "sac"], "figure": f"{name}.png"}
        for algorithm, wall in (("td3", 4.0), ("sac", 5.0)):
            config = TaskConfig(env_steps=1000, algorithms=["td3", "sac"]).for_algorithm(algorithm)
            entry = {"ours": report.aggregate(config, [_run(0, 0.9, _curve(0.5, 0.9), wall=wall),
                                                       _run(1, 1.0, _curve(0.8, 0.7, 1.0), wall=wall)], "ours"),
                     "sb3": report.aggregate(config, [_run(0, 1.0, _curve(0.9), wall=2 * wall),
                                                      _run(1, 0.8, _curve(0.3), wall=2 * wall)], "sb3")}
            entry["comparison"] = report.comparison(entry)
            task[algorithm] = entry
        tasks[name] = task
    return {"command": "make rl", "started": "now", "wall_s": 600.0, "tasks": tasks}


def test_algorithms_of_reads_both_layouts():
    summary = _summary()
    new = report.algorithms_of(summary["tasks"]["husky_goal"])
    assert list(new) == ["td3", "sac"] and new["sac"]["ours"]["algorithm"] == "sac"
    old_task = {"ours": new["td3"]["ours"], "sb3": new["td3"]["sb3"], "comparison": {"x": 1}, "figure": "h.png"}
    assert report.algorithms_of(old_task) == {"td3": {"ours": new["td3"]["ours"], "sb3": new["td3"]["sb3"],
                                                      "comparison": {"x": 1}}}
    with pytest.raises(ValueError, match="neither algorithms nor frameworks"):
        report.algorithms_of({"figure": "h.png"})


def test_the_committed_summary_reads_as_td3():
    with open(os.path.join(PACKAGE_DIR, "results", "rl", "summary.json")) as stream:
        summary = json.load(stream)
    for task in summary["tasks"].values():
        entries = report.algorithms_of(task)
        assert "td3" in entries and {"ours", "sb3"} <= set(entries["td3"])


def test_markdown_has_one_table_per_algorithm_with_the_figures():
    text = report.markdown(_summary())
    td3, sac = text.split("| `summary.json` (TD3")[1], text.split("| `summary.json` (SAC")[1]
    td3 = td3.split("| `summary.json` (SAC")[0]
    assert "2 seeds each" in td3 and "tf_node over ROS | SB3 on the env | target |" in td3
    # ours: finals 0.9 / 1.0 -> 95 % +- 5; steps 2,000 / 1,000 -> median 1,500; wall 4 s, SB3's 8 s -> 0.50 x
    assert "| Husky to goals 0.5-3 m (within 0.2 m in 15 s), 1,000 steps: final success | 95 % ± 5.0 | 90 % ± 10.0 " \
           "| ≥ 95 % |" in td3
    assert "| env steps to 80 % success (median; range over seeds) | 1,500 (1,000-2,000) | – (1 of 2 seeds " \
           "reached it: 1,000) |" in td3
    assert "| wall time per 1,000 env steps (median) | 4.00 s (0.50 ×) | 8.00 s |" in td3
    assert "| each seed's lowest in-loop point after first reaching 80 % | 90/70 % | 90/– % |" in td3
    assert "| worst seed's final success (below the mean) | 90 % (5.0 points) | 80 % (10.0 points) |" in td3
    assert "| gradient steps per env step (husky_goal / ur10_reach) | 0.90 / 0.90 | 0.90 / 0.90 |" in td3
    assert "| wall time per 1,000 env steps (median) | 5.00 s (0.50 ×) | 10.00 s |" in sac
    assert text.count("UR10 to spheres") == 2 and "10.0 min in all" in text


def test_the_report_module_writes_summary_md(tmp_path):
    path = tmp_path / "summary.json"
    path.write_text(json.dumps(_summary()))
    report.main([str(path)])
    assert (tmp_path / "summary.md").read_text() == report.markdown(_summary())

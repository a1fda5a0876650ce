"""The benchmark's tiny sweep (python -m tf_node.bench.run --tiny): it runs and writes the JSON.

No speed assertions: this checks that the closed loop, the floors and the report work, not how fast.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from tf_node.bench import floors

STAGES = ("receive", "compute", "publish", "save", "others")


def test_percentiles_in_ms():
    p = floors.percentiles(np.array([0.001, 0.002, 0.003]))
    assert p["median"] == pytest.approx(2.0) and p["max"] == pytest.approx(3.0)


def test_repeat_checks_take_the_median_of_each_figure_and_the_largest_max():
    # The key configuration's verdict over its measurements (make bench: the sweep's and 4 repeats).
    from tf_node.bench.targets import repeat_checks

    def entry(median, p99, maximum, fraction):
        return {"actor_loop_ms": {"median": median, "p99": p99, "max": maximum}, "roundtrip_ratio": 1.1,
                "roundtrip_ratio_placed": 1.2, "roundtrip_ratio_forward_echo": 1.3,
                "learner_updates_per_s": fraction * 1000.0, "bare_learner_updates_per_s": 1000.0}

    checks = repeat_checks([entry(0.1, 0.2, 3.0, 0.5), entry(0.3, 0.4, 9.0, 0.7), entry(0.2, 0.3, 1.0, 0.9)])
    assert checks["measurements"] == 3
    assert checks["actor_loop_median_ms"][0] == pytest.approx(0.2)
    assert checks["actor_loop_p99_ms"][0] == pytest.approx(0.3)
    assert checks["actor_loop_max_ms"][0] == pytest.approx(9.0)  # the largest, not the median
    assert checks["learner_fraction"][0] == pytest.approx(0.7)


def test_closed_loop_config_turns_each_variant_flag_into_its_setting(tmp_path):
    from tf_node.bench.closed_loop import closed_loop_config
    from tf_node.config import load_config

    timing = str(tmp_path / "timing.npz")
    plain = closed_loop_config(3, [50] * 3, 2, 1, "process", 10, 20, "default", timing)
    assert plain["actors"]["namespaces"] == ["/w3_0", "/w3_1"] and plain["model"]["hidden"] == [50, 50, 50]
    assert plain["ros"]["synchronous_publish"] is True and not plain["actors"].get("timing_detail", False)
    assert plain["actors"]["realtime_priority"] > 0 and plain["timing_log"] == timing
    flagged = closed_loop_config(3, [50] * 3, 1, 0, "process", 10, 20, "queued_publish+normal_class+timing_detail",
                                 timing)
    assert flagged["ros"]["synchronous_publish"] is False
    assert flagged["actors"]["realtime_priority"] == 0 and flagged["actors"]["timing_detail"] is True
    for config in (plain, flagged):  # what tf_node is given, it accepts
        load_config(config)


def test_long_steps_says_what_the_long_steps_did():
    from tf_node.bench.closed_loop import long_steps
    from tf_node.core.timing import DETAIL

    rows = np.zeros((4, len(STAGES) + len(DETAIL)))
    rows[:, 1] = [0.0002, 0.002, 0.003, 0.0015]   # compute, in s: three steps over the 1 ms threshold
    rows[:, 5] = [1, 1, 0, 0]                     # preempted
    rows[:, 6] = [0, 0, 2, 0]                     # waited
    out = long_steps(rows, list(STAGES + DETAIL))
    assert (out["count"], out["preempted"], out["waited"], out["neither"]) == (3, 1, 1, 1)
    assert out["longest"] == {"ms": pytest.approx(3.0), "preempted": 0, "waited": 2}
    assert long_steps(rows[:, :5], list(STAGES)) == {"threshold_ms": 1.0, "count": 3}  # without the detail


@pytest.mark.long
@pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (run through tools/run.sh)")
def test_tiny_sweep_writes_the_json(tmp_path):
    out = tmp_path / "bench"
    subprocess.run([sys.executable, "-m", "tf_node.bench.run", "--tiny", "--out", str(out)], check=True,
                   timeout=240)
    result = json.loads((out / "actor_loop.json").read_text())
    assert result["configs"] and result["scaling"]
    for config in result["configs"]:
        for key in ("width", "depth", "params", "learner_updates_per_s", "bare_learner_updates_per_s",
                    "roundtrip_ratio", "roundtrip_ratio_placed", "roundtrip_ratio_forward_echo",
                    "forward_echo_ratio_placed"):
            assert np.isfinite(config[key]), key
        for key in ("actor_loop_ms", "roundtrip_ms"):
            assert set(config[key]) >= {"median", "p99", "max"}
        assert set(config["stages_ms"]) == set(STAGES)
        for stage in STAGES:
            assert set(config["stages_ms"][stage]) >= {"median", "p99"}
        assert set(config["floor_rospy_roundtrip_ms"]) >= {"median", "p99"}
        assert set(config["floor_rospy_placed_roundtrip_ms"]) >= {"median", "p99"}
        assert set(config["floor_forward_echo_roundtrip_ms"]) >= {"median", "p99"}
        assert "median" in config["floor_forward_ms"]
        assert config["steps_measured"] > 0
        # config/bench.yaml asks for SCHED_FIFO (refused, the scheduling says why and the run goes on)
        assert config["scheduling"].startswith("SCHED_FIFO 10"), config["scheduling"]
        long = config["long_steps"]
        assert 0 <= long["count"] <= config["steps_measured"]
        assert set(long) == {"threshold_ms", "count"}  # no timing_detail variant in the tiny plan
        loop = config["actor_loop_ms"]["median"]
        assert 0 < loop and config["roundtrip_ms"]["median"] > 0
    assert [c["variant"] for c in result["configs"]] == ["default"]
    for row in result["scaling"]:
        assert set(row) >= {"actors", "learners", "actor_steps_per_s", "learner_updates_per_s"}
        assert row["actor_steps_per_s"] > 0
    # the tiny plan measures the key configuration once (make bench: 4 repeats more; test_repeat_checks below)
    assert result["key_repeats"] == []
    checks = result["key_config"]["checks"]
    assert checks["measurements"] == 1 and len(result["key_config"]["checks_of_each"]) == 1
    assert set(checks) >= {"roundtrip_ratio", "roundtrip_ratio_placed", "roundtrip_ratio_forward_echo"}
    assert np.isfinite(result["key_config"]["forward_echo_ratio_placed"])
    for config in result["configs"]:
        assert len(config["floor_rospy_before_after_median_ms"]) == 2
    assert "Key configuration" in (out / "table.md").read_text()
    for png in ("fig7_width.png", "fig8_depth.png", "scaling.png"):
        assert (out / png).stat().st_size > 0
    assert not os.path.exists(out / "tmp")

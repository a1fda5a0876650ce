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
        if "timing_detail" in config["variant"]:  # what the long steps did
            assert max(long["preempted"], long["waited"], long["neither"]) <= long["count"]
            assert long["longest"]["ms"] == pytest.approx(config["actor_loop_ms"]["max"])
        else:
            assert set(long) == {"threshold_ms", "count"}
        loop = config["actor_loop_ms"]["median"]
        assert 0 < loop and config["roundtrip_ms"]["median"] > 0
    assert [c["variant"] for c in result["configs"]] == ["default", "timing_detail"]
    for row in result["scaling"]:
        assert set(row) >= {"actors", "learners", "actor_steps_per_s", "learner_updates_per_s"}
        assert row["actor_steps_per_s"] > 0
    # the key configuration's verdict is over the sweep's measurement and its repeat
    assert len(result["key_repeats"]) == 1 and "key_repeat1" in result["key_repeats"][0]["sweeps"]
    checks = result["key_config"]["checks"]
    assert checks["measurements"] == 2 and len(result["key_config"]["checks_of_each"]) == 2
    assert set(checks) >= {"roundtrip_ratio", "roundtrip_ratio_placed", "roundtrip_ratio_forward_echo"}
    assert np.isfinite(result["key_config"]["forward_echo_ratio_placed"])
    loops = [c["actor_loop_median_ms"][0] for c in result["key_config"]["checks_of_each"]]
    assert checks["actor_loop_median_ms"][0] == pytest.approx(float(np.median(loops)))
    assert checks["actor_loop_max_ms"][0] == max(c["actor_loop_max_ms"][0] for c in result["key_config"]["checks_of_each"])
    for config in result["configs"] + result["key_repeats"]:
        assert len(config["floor_rospy_before_after_median_ms"]) == 2
    assert "Key configuration" in (out / "table.md").read_text()
    for png in ("fig7_width.png", "fig8_depth.png", "scaling.png"):
        assert (out / png).stat().st_size > 0
    assert not os.path.exists(out / "tmp")

"""make sim-bench end to end at a tiny size: every world builds, is driven and timed, and the summary holds
every figure the README quotes (no timing is asserted: speed is the benchmark's, not a unit test's)."""
import json

from tf_node.sim import bench


def test_sim_bench_tiny_run_writes_its_summary(tmp_path):
    summary = bench.run(str(tmp_path), rounds=1, periods=3, plots=False)
    written = json.loads((tmp_path / "bench.json").read_text())
    assert written["worlds"].keys() == summary["worlds"].keys()
    assert set(written["worlds"]) == {"husky (generic)", "husky (HuskyWorld)", "ur10 (generic)", "ur10 (Ur10World)",
                                      "panda", "iiwa (1 ms step)", "husky with laser, IMU, bumper"}
    assert all(w["control_periods_per_s"] > 0 for w in written["worlds"].values())
    assert set(written["generic_over_class_ratio"]) == {"husky", "ur10"}
    assert {"front_laser", "imu", "bumper", "scene_camera", "camera"} <= set(written["sensors"])
    assert written["sensors"]["front_laser"]["samples"] == 360
    assert set(written["targets"]["met"]) == {"husky_ratio", "ur10_ratio", "laser_share"}

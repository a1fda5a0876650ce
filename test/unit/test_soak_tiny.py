"""A 21-second soak (after a 6-second fault-free reference run) (python -m tf_node.studies.soak with every period
scaled down): it runs every fault and writes the summary and the plot. No speed assertions: this checks the
soak's machinery, not the figures. The periods give each count its bound with room: 8 edits (>= 7), kills at 7
and 14 s (>= 2; the last one's learner has 7 s to restart before the final status, 3 s at the 33 s soak this
was), checkpoints every 6 s (>= 2), fuzz bursts at 10 and 20 s, 10 s windows over a log of 25 s and more (>= 2)"""
import json
import shutil
import subprocess
import sys

import pytest


@pytest.mark.long
@pytest.mark.skipif(shutil.which("roscore") is None, reason="needs ROS (run through tools/run.sh)")
def test_a_short_soak_runs_every_fault_and_writes_the_summary(tmp_path):
    out = tmp_path / "soak"
    subprocess.run([sys.executable, "-m", "tf_node.studies.soak", "--out", str(out), "--minutes", "0.35",
                    "--edit_every_s", "2.5", "--fuzz_every_s", "10", "--kill_every_s", "7",
                    "--checkpoint_every_s", "6", "--sample_s", "2", "--window_s", "10",
                    "--reference_runs", "1", "--reference_minutes", "0.1"], check=True, timeout=300)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["crashes"] == []
    assert summary["kills"] >= 2 and summary["tf_edits"] >= 7 and summary["fuzzed_messages"] > 100
    final = summary["final_status"]
    assert sum(final["learner_restarts"]) == summary["kills"] and final["learners_stopped"] == []
    assert final["checkpoints_written"] >= 2 and summary["checkpoints_loaded_back"] >= 1
    assert summary["checkpoint_problems"] == []
    assert len(summary["actor_loop_windows"]) >= 2
    # The fault-free reference ran and every window is judged against it; the descriptors are judged flat
    # (the verdicts are figures of this machine, not asserted here).
    assert len(summary["reference_runs"]) == 1 and summary["reference_runs"][0]["steps"] > 100
    assert len(summary["windows_p99_over_reference_max"]) == len(summary["actor_loop_windows"])
    # the class the actor ran at: SCHED_FIFO 10 as make bench's, or why the machine refused it
    assert all(w["scheduling"] for w in summary["actor_loop_windows"] + summary["reference_runs"])
    assert {"fds_flat", "threads_flat", "actor_loop_p99_within_reference_spread"} <= set(summary["targets"])
    assert final["learner_updates"] > 0 and final["actor_steps"] > 500
    assert (out / "soak.png").stat().st_size > 10000


def test_a_run_without_the_nodes_timing_log_fails_the_loop_target(tmp_path):
    # Seen once in CI: tf_node left no timing log (it writes it at shutdown), the soak had no window to judge,
    # and the loop target passed over none at all.
    import argparse

    from tf_node.studies import soak

    args = argparse.Namespace(out=str(tmp_path), window_s=15.0, minutes=0.5, edit_every_s=4.0, fuzz_every_s=20.0,
                              kill_every_s=10.0, checkpoint_every_s=10.0, sample_s=2.0, reference_runs=1,
                              reference_minutes=0.1, realtime_priority=10)
    summary = {"samples": [{"t": float(t), "rss_mb": 100.0, "threads": 12, "fds": 50} for t in range(0, 30, 2)],
               "crashes": [], "final_status": {}, "reference_runs": [{"loop_ms_p99": 1.0}]}
    result = soak.finish(str(tmp_path), args, summary)
    assert result["actor_loop_windows"] == [] and result["timing_log_missing"]
    assert result["targets"]["actor_loop_p99_within_reference_spread"] is False

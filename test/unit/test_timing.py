"""The actor's timing log and scheduling (issue 6): the stats topic's window figures, the per-step context
switches that tell why a step took long, and the real-time class for the threads that run steps."""
import os
import threading

import numpy as np
import pytest

from tf_node.bench.closed_loop import long_steps
from tf_node.config import ConfigError, load_config
from tf_node.core import actor as actor_module
from tf_node.core.affinity import set_realtime
from tf_node.core.timing import DETAIL, STAGES, TimingLog, window_figures
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter
from test_system import World


def test_window_figures_are_the_loop_quantiles_and_the_stage_medians():
    rows = np.random.default_rng(0).exponential(1e-4, (999, len(STAGES)))
    figures = window_figures(rows)
    loop_ms = rows[:, :4].sum(axis=1) * 1e3
    assert figures["loop_median"] == pytest.approx(np.median(loop_ms))
    assert figures["loop_p99"] == pytest.approx(np.percentile(loop_ms, 99))
    assert figures["loop_max"] == pytest.approx(loop_ms.max())
    for i, stage in enumerate(STAGES):
        assert figures[f"{stage}_median"] == pytest.approx(np.median(rows[:, i]) * 1e3)
    assert window_figures(np.zeros((0, len(STAGES)))) == {}


def test_window_figures_ignore_the_detail_columns():
    log = TimingLog(10, detail=True)
    log.record(0.001, 0.002, 0.003, 0.004, 0.5)
    log.record_detail(7, 9)
    rows = log.window()
    assert rows.shape == (1, len(STAGES) + len(DETAIL)) and list(rows[0, 5:]) == [7, 9]
    assert window_figures(rows)["loop_max"] == pytest.approx(10.0)
    assert window_figures(rows)["others_median"] == pytest.approx(500.0)


def _params(tmp_path, actors):
    return {"seed": 0, "model": {"input_shapes": [[3]], "output_shape": [3], "hidden": [8]},
            "learners": {"count": 1, "mode": "serial", "batch_size": 4}, "replay": {"capacity": 100, "min_size": 8},
            "transfer": {"files": ["demo_linear.py"], "watch": False, "params": {"action_scale": 1.0}},
            "checkpoint_path": str(tmp_path / "checkpoint.pt"), "actors": actors}


@pytest.fixture
def system_with(tmp_path):
    """``system_with(warnings, **actors)``: a started serial System whose warnings go to the list; shut down
    after the test, even when it fails."""
    started = []

    def make(warnings, **actors):
        system = System(load_config(_params(tmp_path, actors)), FakeAdapter(), log=lambda line: None,
                        warn=warnings.append)
        system.start()
        started.append(system)
        return system

    yield make
    for system in started:
        system.shutdown()


def _written_log(system, tmp_path):
    """The timing log ``write_timing_log`` writes, as a dict of arrays."""
    path = tmp_path / "timing.npz"
    system.write_timing_log(str(path))
    with np.load(path) as data:
        return {key: data[key] for key in data.files}


def test_timing_detail_counts_each_steps_context_switches(tmp_path, system_with):
    system = system_with([], timing_detail=True)
    World(system).run(20)
    rows = system.actors[0].timing.rows()
    assert rows.shape == (20, len(STAGES) + len(DETAIL))
    assert (rows[:, 5:] >= 0).all() and (rows[:, 5:] == rows[:, 5:].round()).all()
    log = _written_log(system, tmp_path)
    assert list(log["columns"]) == list(STAGES + DETAIL) and list(log["scheduling"]) == ["normal"]


def test_a_refused_realtime_class_is_logged_once_and_the_steps_go_on(tmp_path, system_with, monkeypatch):
    asked = []
    monkeypatch.setattr(actor_module, "set_realtime", lambda p: asked.append(p) or "refused: no CAP_SYS_NICE")
    warnings = []
    system = system_with(warnings, realtime_priority=20)
    World(system).run(5)
    other = threading.Thread(target=lambda: World(system, seed=1).run(3))  # a second thread: asked again
    other.start()
    other.join()
    assert asked == [20, 20]
    assert len(warnings) == 1 and "realtime_priority" in warnings[0] and "CAP_SYS_NICE" in warnings[0]
    assert system.status()["actor_steps"] == 8 and len(system.adapter.published("/demo/action")) == 8
    assert "refused" in str(_written_log(system, tmp_path)["scheduling"][0])


def test_a_granted_realtime_class_is_asked_for_once_per_thread(system_with, monkeypatch):
    asked = []
    monkeypatch.setattr(actor_module, "set_realtime", lambda p: asked.append(p) or "")
    warnings = []
    system = system_with(warnings, realtime_priority=5)
    World(system).run(10)
    assert asked == [5] and warnings == []
    assert system.actors[0]._realtime_threads == {threading.get_ident()}


def test_no_realtime_priority_asks_for_nothing(system_with, monkeypatch):
    monkeypatch.setattr(actor_module, "set_realtime", lambda p: pytest.fail("asked for SCHED_FIFO"))
    World(system_with([])).run(3)


def test_set_realtime_reports_a_refusal_instead_of_raising():
    before = os.sched_getscheduler(0)
    assert "refused" in set_realtime(100)  # outside 1-99: the kernel refuses it whoever asks
    assert os.sched_getscheduler(0) == before


def test_realtime_priority_outside_the_fifo_range_is_a_config_error():
    with pytest.raises(ConfigError, match="actors.realtime_priority"):
        load_config({"actors": {"realtime_priority": 100}})


def test_long_steps_say_what_the_thread_did():
    columns = list(STAGES + DETAIL)
    rows = np.zeros((5, len(columns)))
    rows[:, 0] = [0.0001, 0.002, 0.003, 0.0005, 0.004]   # three steps over 1 ms
    rows[:, 5] = [1, 1, 0, 0, 2]                         # preempted
    rows[:, 6] = [0, 1, 0, 3, 0]                         # waited
    long = long_steps(rows, columns)
    assert long == {"threshold_ms": 1.0, "count": 3, "preempted": 2, "waited": 1, "neither": 1,
                    "longest": {"ms": pytest.approx(4.0), "preempted": 2, "waited": 0}}
    assert long_steps(rows[:, :5], list(STAGES)) == {"threshold_ms": 1.0, "count": 3}

"""make rl-profile's parts without ROS: /proc parsing, the process tree, the groups, CPU in a window, the learner's
breakdown and the figure, worked by hand; and the sampler on this test's own process."""
import os
from types import SimpleNamespace

import pytest

from tf_node.bench import rl_profile
from tf_node.bench.rl_profile import TICKS, Seen


def test_parse_stat_takes_a_command_name_with_spaces_and_parentheses():
    line = "4242 (tf_node (x) 1) S 4200 4242 4242 0 -1 4194560 100 0 0 0 250 37 0 0 20 0 9 0 123456 1000 50"
    stat = rl_profile.parse_stat(line)
    assert (stat.pid, stat.comm, stat.ppid, stat.utime, stat.stime, stat.starttime) == \
        (4242, "tf_node (x) 1", 4200, 250, 37, 123456)


def test_parse_stat_reads_this_process():
    stat = rl_profile.read_stat(os.getpid())
    assert stat.pid == os.getpid() and stat.ppid == os.getppid() and stat.utime + stat.stime > 0
    assert rl_profile.read_stat(2 ** 22 + 1) is None  # beyond pid_max: no such process


def test_descendants_walk_the_tree_from_the_roots_only():
    parents = {1: 0, 10: 1, 11: 10, 12: 11, 13: 10, 20: 1, 21: 20, 30: 99}
    assert sorted(rl_profile.descendants(parents, [10, 30])) == [10, 11, 12, 13, 30]
    assert rl_profile.descendants(parents, [55]) == []


def _seen(pid, ppid, args=(), namespace="", samples=()):
    return Seen(pid, ppid, "x", list(args), namespace, list(samples))


def test_groups_name_the_node_its_learners_helpers_worlds_and_ros():
    node = _seen(100, 10, ["python", "/x/tf_node", "__name:=tf_node"])
    learner, writer, server = _seen(300, 200), _seen(301, 200), _seen(200, 100)
    world = _seen(400, 10, ["bullet_sim", "__name:=bullet_sim"], namespace="world1")
    rosout = _seen(500, 20, ["rosout", "__name:=rosout"])
    forkserver = _seen(600, 1, ["python", "-c", "from multiprocessing.forkserver import main; main(63)"])
    seen = [node, learner, writer, server, world, rosout, forkserver]
    parents = {s.pid: s.ppid for s in seen}
    assert rl_profile.node_pid_of(seen) == 100
    groups = [rl_profile.group_of(s, [300], 100, parents) for s in seen]
    assert groups == ["tf_node (actors)", "learner 0", "tf_node helpers", "tf_node helpers", "world1", "ROS",
                      "tf_node helpers"]


def test_ticks_between_take_each_end_from_the_last_sample_before_it():
    seen = _seen(1, 0, samples=[(1.0, 10, 1), (2.0, 30, 2), (3.0, 70, 5)])
    assert seen.ticks_between(1.5, 3.0) == (60, 4)  # from the sample at 1.0 to the one at 3.0
    assert seen.ticks_between(2.0, 2.5) == (0, 0)
    assert seen.ticks_between(0.5, 2.0) == (30, 2)  # first seen after the start: everything it used counts
    assert seen.ticks_between(0.0, 0.5) == (0, 0)


def test_process_rows_sum_a_group_and_give_its_share_of_a_core():
    node = _seen(100, 10, ["tf_node", "__name:=tf_node"], samples=[(0.0, 0, 0), (2.0, TICKS, 0)])
    a = _seen(401, 10, namespace="world0", samples=[(0.0, 0, 0), (2.0, TICKS // 2, TICKS // 2)])
    b = _seen(402, 10, namespace="world0", samples=[(1.0, 0, 0), (2.0, TICKS, 0)])
    rows = rl_profile.process_rows([node, a, b], [], {100: 10, 401: 10, 402: 10}, {"run": (0.0, 2.0)})
    by_name = {row["process"]: row for row in rows}
    assert [row["process"] for row in rows] == ["tf_node (actors)", "world0"]
    assert by_name["world0"]["run"] == {"cpu_s": 2.0, "user_s": 1.5, "system_s": 0.5, "share_of_core": 1.0}
    assert by_name["tf_node (actors)"]["run"]["share_of_core"] == 0.5 and by_name["world0"]["pids"] == [401, 402]


def test_windows_snap_to_sample_times():
    times = [1.0, 2.0, 3.0]
    assert rl_profile.snap(times, 1.5, 2.9) == (1.0, 2.0)
    assert rl_profile.snap(times, 0.5, 3.5) == (1.0, 3.0)


def test_machine_cores_over_a_window():
    machine = [(0.0, 0, 0), (1.0, TICKS, 2 * TICKS), (3.0, 4 * TICKS, 6 * TICKS)]
    assert rl_profile.machine_cores(machine, 0.0, 3.0) == pytest.approx(4 / 3)
    assert rl_profile.machine_cores(machine, 0.5, 1.5) is None  # one sample: no span


def _stats(updates, **seconds):
    values = dict(sample_s=0.0, update_s=0.0, publish_s=0.0, paced_s=0.0, idle_s=0.0, loop_s=0.0)
    values.update(seconds)
    return SimpleNamespace(updates=updates, **values)


def test_learner_breakdown_whole_and_since_a_message():
    first = _stats(10, sample_s=0.1, update_s=1.0, publish_s=0.1, paced_s=0.0, idle_s=4.0, loop_s=5.3)
    last = _stats(1010, sample_s=0.3, update_s=4.0, publish_s=0.3, paced_s=1.0, idle_s=4.0, loop_s=10.3)
    window = rl_profile.learner_breakdown(last, first)
    assert window["updates"] == 1000
    assert window["seconds"]["update_s"] == pytest.approx(3.0) and window["seconds"]["other_s"] == pytest.approx(0.6)
    assert window["share_of_loop"]["update_s"] == pytest.approx(0.6)
    assert window["ms_per_update"]["update"] == pytest.approx(3.0)
    assert window["ms_per_update"]["busy"] == pytest.approx(3.4)
    whole = rl_profile.learner_breakdown(last)
    assert whole["updates"] == 1010 and whole["share_of_loop"]["idle_s"] == pytest.approx(4.0 / 10.3)
    assert rl_profile.learner_breakdown(_stats(0))["ms_per_update"] == {}


def test_the_sampler_finds_this_process_and_its_ticks_grow():
    sampler = rl_profile.Sampler([os.getpid()], rescan=2)
    sampler.sample()
    sum(i * i for i in range(300000))  # some CPU of this process between the samples
    sampler.sample()
    sampler.sample()  # not a full scan: the known pid only
    (seen,) = [s for s in sampler.processes.values() if s.pid == os.getpid()]
    assert len(seen.samples) == 3 and seen.samples[-1][1] + seen.samples[-1][2] >= seen.samples[0][1] + seen.samples[0][2]
    assert any("pytest" in arg or "python" in arg for arg in seen.args)
    assert len(sampler.machine) == 3 and sampler.machine[-1][2] >= sampler.machine[0][2]


def test_the_figure_is_drawn_from_a_result(tmp_path):
    learner = rl_profile.learner_breakdown(_stats(100, update_s=0.3, sample_s=0.02, loop_s=0.5))
    row = {"process": "learner 0", "learning": {"user_s": 1.0, "system_s": 0.1, "cpu_s": 1.1, "share_of_core": 0.5}}
    result = {"windows": {"learning": {"seconds": 2.2}}, "processes": [row], "task": "husky_goal", "algorithm": "td3",
              "env_steps": 3000, "learners": [{"learning": learner, "whole_run": learner}], "note": "a note"}
    rl_profile.plot(result, str(tmp_path / "profile.png"))
    assert (tmp_path / "profile.png").stat().st_size > 5000


def test_bad_arguments_name_the_culprit():
    with pytest.raises(SystemExit, match="--task husky: .* has tasks husky_goal, ur10_reach"):
        rl_profile.main(["--task", "husky"])
    with pytest.raises(SystemExit, match="--env_steps 500: must exceed learning_starts 1000"):
        rl_profile.main(["--env_steps", "500"])

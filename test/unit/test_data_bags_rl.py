"""Bags into RL transitions (tf_node.data.bags with an RL rule): a recording of an online run, converted
through the same TFs, gives back the transitions the run stored, no master needed.

The online run is the ROS-free system on the point task (test_rl_system's lockstep worlds); the test plays
rosbag record beside it, writing each state, each command and each ~episode_starts message with a record
time, as ``record:=true`` would.
"""
import os

import genpy
import numpy as np
import pytest
import rosbag
from geometry_msgs.msg import Vector3, Vector3Stamped

from tf_node.data import bags
from tf_node.msg import EpisodeStart
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter

from test_rl_system import POINT_TF, PointWorlds, point_config, systems  # noqa: F401 - the fixture

HERE = os.path.dirname(os.path.abspath(__file__))
STARTS_TOPIC = "/tf_node/episode_starts"


class RecordedPointWorlds(PointWorlds):
    """The lockstep point worlds with a recorder: states at 0.1 s steps, the episode start 1 ms and the answer
    2 ms after the state they follow (the order a recording of a lockstep run has)."""

    def __init__(self, system, namespaces, bag, episode_starts=True, start_delay=0.001, record_from=0.0,
                 command_delay=0.002):
        super().__init__(system, namespaces)
        self.bag = bag
        self.now = 0.0
        self.start_delay = start_delay
        self.record_from = record_from
        for ns in namespaces:
            self.adapter.listeners[f"/{ns}/point/cmd"].append(
                lambda msg, ns=ns: self.write(f"/{ns}/point/cmd", msg, self.now + command_delay))
        if episode_starts:
            system.episode_start_sinks.append(self.record_start)

    def write(self, topic, msg, t):
        if t >= self.record_from:  # a recorder started late misses what came before
            self.bag.write(topic, msg, t=genpy.Time.from_sec(t))

    def record_start(self, record):
        msg = EpisodeStart(actor=record.actor, number=record.number, evaluation=record.evaluation,
                           eval_index=record.eval_index, attempts=record.attempts)
        if record.stamp is not None:
            msg.header.stamp = genpy.Time.from_sec(record.stamp)
        self.write(STARTS_TOPIC, msg, self.now + self.start_delay)

    def publish(self, ns):
        self.now += 0.1
        msg = Vector3Stamped(vector=Vector3(self.x[ns], 0.0, 0.0))
        msg.header.seq = self.seq[ns] + 1
        msg.header.stamp.secs = self.seq[ns] + 1
        self.write(f"/{ns}/point/state", msg, self.now)
        super().publish(ns)


def rows(columns):
    """The transitions as sorted rows (the replay interleaves the actors; a conversion lists them by actor)."""
    table = np.concatenate([np.asarray(c, dtype=np.float64).reshape(len(c), -1) for c in columns], axis=1)
    return table[np.lexsort(table.T[::-1])]


def record_run(tmp_path, systems, steps=160, episode_starts=True, recorder=None, **sections):  # noqa: F811
    config = point_config(tmp_path, namespaces=("p0", "p1"), **sections)
    system = systems(config)
    path = str(tmp_path / "run.bag")
    with rosbag.Bag(path, "w") as bag:
        RecordedPointWorlds(system, ("p0", "p1"), bag, episode_starts, **(recorder or {})).run(steps)
    stored = system.replay.state_dict()
    fields = system.algorithm.replay_fields()
    return config, path, [stored[name].numpy() for name, _ in fields], fields


def convert(config, path, **kwargs):
    return bags.load_bags(path, bags.Conversion.of(config, [POINT_TF]), cache=False, **kwargs)


@pytest.mark.parametrize("reader", ["rosbags", "rosbag"])
def test_a_recording_gives_back_the_transitions_the_run_stored(tmp_path, systems, reader):  # noqa: F811
    # Two actors, evaluations among the training episodes (recorded starts tell which), time limits and
    # terminal ends, random actions then the policy's, bounds of +-2 (the replay keeps actions in [-1, 1]).
    config, path, online, fields = record_run(
        tmp_path, systems, algorithm={"action_low": [-2.0], "action_high": [2.0]},
        episodes={"max_steps": 10, "eval_every_steps": 60, "eval_episodes": 2}, replay={"min_size": 60})
    arrays, report = convert(config, path, reader=reader)
    assert [name for name, _ in fields] == list(arrays)
    assert report.samples == len(online[0]) > 200
    assert not report.rejected and not report.actions_clipped
    expected, got = rows(online), rows([arrays[name] for name, _ in fields])
    assert np.allclose(got, expected, atol=1e-6, rtol=0.0)
    assert np.array_equal(arrays["terminal"].sum(), online[-1].sum()) and online[-1].sum() > 0  # terminals too
    assert report.episodes > 20


def test_without_recorded_starts_episodes_follow_the_tfs_from_the_first_state(tmp_path, systems):  # noqa: F811
    # A foreign recording has no ~episode_starts: the reset TF runs at the first state and after each end, as
    # the node does online; without evaluations that gives the very same transitions.
    config, path, online, fields = record_run(tmp_path, systems, episode_starts=False,
                                              episodes={"max_steps": 12}, replay={"min_size": 50})
    arrays, report = convert(config, path)
    assert np.allclose(rows([arrays[name] for name, _ in fields]), rows(online), atol=1e-6, rtol=0.0)


def test_starts_and_commands_recorded_after_the_states_that_follow_them(tmp_path, systems):  # noqa: F811
    # rosbag records each topic on its own connection: here every start message and every command is recorded
    # 0.25 s late, after the actor's next state. The conversion keeps the states until the start, then takes
    # those stamped after the reset, and holds each state until the stamped command of the one before it has
    # come: the same transitions as the run's.
    config, path, online, fields = record_run(
        tmp_path, systems, replay={"min_size": 60}, recorder={"start_delay": 0.25, "command_delay": 0.25},
        episodes={"max_steps": 10, "eval_every_steps": 60, "eval_episodes": 2})
    arrays, _ = convert(config, path)
    assert np.allclose(rows([arrays[name] for name, _ in fields]), rows(online), atol=1e-6, rtol=0.0)


def test_a_recorder_started_late_gives_a_part_of_the_transitions(tmp_path, systems):  # noqa: F811
    # The recorder misses the first 5 s: the first episodes and their start messages. The conversion runs the
    # missed resets again (the goals come from episode.rng in order): every transition is one the run stored.
    config, path, online, fields = record_run(tmp_path, systems, replay={"min_size": 60}, recorder={"record_from": 5.0},
                                              episodes={"max_steps": 10})
    arrays, _ = convert(config, path)
    got, expected = rows([arrays[name] for name, _ in fields]), rows(online)
    assert 0.75 * len(expected) < len(got) < len(expected)
    distance = np.abs(got[:, None, :] - expected[None, :, :]).max(axis=2).min(axis=1)
    assert distance.max() < 1e-6


@pytest.mark.parametrize("reader", ["rosbags", "rosbag"])
def test_a_folder_with_a_damaged_recording_gives_the_transitions_of_the_others(tmp_path, systems, reader):  # noqa: F811
    # Issue #28 item 14 with an RL rule: a teleop bag of the folder is damaged inside its data. Its states up to
    # the damage went through the RL TFs (episodes, rewards kept between calls) before the damage was met; the
    # conversion starts again without it, so the run's own bag gives exactly the transitions the run stored.
    from test_data_bags import damage_in_the_middle

    config, path, online, fields = record_run(tmp_path, systems, replay={"min_size": 60}, episodes={"max_steps": 10})
    folder = tmp_path / "bags"
    folder.mkdir()
    os.replace(path, folder / "b_run.bag")
    damaged = write_commands_bag(folder / "a_teleop.bag", [0.5] * 4000)
    damage_in_the_middle(damaged)
    arrays, report = convert(config, str(folder), reader=reader)
    assert np.allclose(rows([arrays[name] for name, _ in fields]), rows(online), atol=1e-6, rtol=0.0)
    assert list(report.damaged) == [damaged] and "1 damaged bag skipped" in report.summary()
    with pytest.raises(bags.DatasetError, match=rf"{damaged}: damaged bag, reading stopped at message [\d,]+ of"):
        convert(config, damaged, reader=reader)


def write_commands_bag(path, commands, states=None, start_stamp=1, stamp_step=1.0, late=None):
    """States 0.1 s apart (x = 0.1 i), each followed after 2 ms by the command ``commands[i]`` (None: none).
    Stamps ``stamp_step`` apart; ``late`` maps a state's index to how much later it is recorded."""
    with rosbag.Bag(str(path), "w") as bag:
        for i, command in enumerate(commands):
            msg = Vector3Stamped(vector=Vector3(0.1 * i if states is None else states[i], 0.0, 0.0))
            msg.header.stamp = genpy.Time.from_sec(start_stamp + stamp_step * i)
            delay = (late or {}).get(i, 0.0)
            bag.write("/p0/point/state", msg, t=genpy.Time.from_sec(1.0 + 0.1 * i + delay))
            if command is not None:
                bag.write("/p0/point/cmd", Vector3Stamped(vector=Vector3(command, 0.0, 0.0)),
                          t=genpy.Time.from_sec(1.0 + 0.1 * i + 0.002))
    return str(path)


def test_commands_out_of_bounds_are_clipped_and_a_missing_command_leaves_the_step_out(tmp_path):
    config = point_config(tmp_path, episodes={"max_steps": 1000}, actors={"pairing_window_s": 0.25})
    commands = [0.5, 3.0, 0.2, None, None, -0.4, 0.1]
    arrays, report = convert(config, write_commands_bag(tmp_path / "teleop.bag", commands))
    # State 0 starts the episode (as online, the state at a reset is from before it). A step's action is the
    # latest command recorded before the next state, while it is at most pairing_window_s old (a world holds
    # its last command): s1->s2 takes 3.0 (clipped to the bound 1), s2->s3 0.2, s3->s4 0.2 again (0.198 s
    # old), s4->s5 none (0.298 s old: left out, counted as unpaired), s5->s6 -0.4.
    assert report.unpaired == 1 and report.actions_clipped == 1
    assert arrays["action"][:, 0].tolist() == pytest.approx([1.0, 0.2, 0.2, -0.4])
    # The observation is x minus the episode's goal: the rows are the steps from states 1, 2, 3 and 5.
    offsets = arrays["obs_0"][:, 0] - arrays["obs_0"][0, 0]
    assert offsets.tolist() == pytest.approx([0.0, 0.1, 0.2, 0.4], abs=1e-6)
    assert (arrays["next_obs_0"] - arrays["obs_0"])[:, 0].tolist() == pytest.approx([0.1] * 4, abs=1e-6)


def test_a_state_recorded_after_its_answer_is_placed_back_by_its_stamp(tmp_path):
    # A real-time world (stamps 0.1 s apart, as the record clock), recorded on a busy machine: states 8 and 13
    # reach the recorder 30 ms late, after the node's answer to them. By record time alone, that answer
    # (recorded 28 ms before the state, more than bags.reorder_s) would be taken as the command of the step
    # into the state; the stamps tell when the state came, and each step keeps its own command.
    config = point_config(tmp_path, episodes={"max_steps": 1000})
    commands = [0.05 * i - 0.4 for i in range(16)] + [None]
    converted = []
    for late in ({}, {8: 0.03, 13: 0.03}):
        bag = write_commands_bag(tmp_path / f"late{len(late)}.bag", commands, start_stamp=10, stamp_step=0.1,
                                 late=late)
        arrays, report = convert(config, bag)
        assert report.unpaired == 0 and report.samples >= 13
        converted.append(arrays)
    on_time, late = converted
    # The same transitions as the recording without delays, whose steps each take the answer to their state.
    answers = np.array(commands[1:-1])
    assert all(np.abs(answers - action).min() < 1e-6 for action in on_time["action"][:, 0])
    for name in on_time:
        assert np.array_equal(late[name], on_time[name]), name


def test_an_rl_conversion_needs_a_recorded_action_tf(tmp_path):
    source = open(POINT_TF).read().split("@recorded_action")[0]
    tf_file = tmp_path / "no_recorded_action.py"
    tf_file.write_text(source)
    config = point_config(tmp_path, transfer={"files": [str(tf_file)]})
    bag = write_commands_bag(tmp_path / "r.bag", [0.1, 0.2])
    with pytest.raises(bags.DatasetError, match="no_recorded_action.py.*@recorded_action"):
        bags.load_bags(bag, bags.Conversion.of(config, [str(tf_file)]), cache=False)


def test_a_named_episode_starts_topic_must_be_in_the_bags(tmp_path):
    config = point_config(tmp_path, bags={"episode_starts": "/other/episode_starts"})
    bag = write_commands_bag(tmp_path / "r.bag", [0.1, 0.2])
    with pytest.raises(bags.DatasetError, match="/other/episode_starts holds no tf_node/EpisodeStart"):
        convert(config, bag)


def test_the_offline_stage_of_an_rl_rule_trains_on_a_recording(tmp_path, systems):  # noqa: F811
    (tmp_path / "online").mkdir()
    _, path, online, _ = record_run(tmp_path / "online", systems, episodes={"max_steps": 10}, replay={"min_size": 40})
    config = point_config(tmp_path, namespaces=("p0", "p1"),
                          offline={"enabled": True, "dataset": path, "max_updates": 30, "batch_size": 16,
                                   "eval_every": 10},
                          bags={"cache_dir": str(tmp_path / "cache"), "progress": False})
    first = System(config, FakeAdapter(), log=lambda line: None)
    assert first.run_offline().updates == 30
    assert first.bag_reports["offline.dataset"].samples == len(online[0])
    again = System(config, FakeAdapter(), log=lambda line: None)  # the second run: from the cache
    again.run_offline()
    assert again.bag_reports["offline.dataset"].cached


def test_the_ur10_recorded_action_inverts_its_action_tf():
    # rl_ur10_reach.py's @recorded_action reads back the joint steps its @action commanded from a state.
    from sensor_msgs.msg import JointState

    from tf_node.config import TRANSFER_DIR
    from tf_node.core.episodes import Episode
    from tf_node.sim.thesis_ur10 import JOINT_NAMES
    from tf_node.tasks.ur10_reach import Ur10ReachParams, Ur10ReachTask
    from tf_node.transfer.loader import load_file

    functions, flawed = load_file(os.path.join(TRANSFER_DIR, "rl_ur10_reach.py"))
    assert not flawed
    by_name = {f.name: f.function for f in functions}
    episode = Episode(0, np.random.default_rng(0))
    episode.data["task"] = Ur10ReachTask.start(Ur10ReachParams(), episode.rng)
    state = JointState(name=list(reversed(JOINT_NAMES)), position=[0.3, -0.2, 0.1, -1.0, 0.5, 0.25])
    action = [0.05, -0.08, 0.02]
    command = by_name["move"](action, state, episode)
    assert by_name["recorded_move"](command, joints=state) == pytest.approx(action, abs=1e-9)
    assert by_name["recorded_move"](command, joints=None) is None

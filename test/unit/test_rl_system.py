"""The RL rules through the whole ROS-free system (System + FakeAdapter): transitions of one actor in
order, terminal versus time-limit ends, resets through the world's services, evaluation episodes, bad
rewards, failing resets, and a TD3 and a SAC run that learn the point task, serial and seeded."""
import csv
import os
import time

import numpy as np
import pytest
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped

from tf_node.config import ConfigError, load_config
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter

HERE = os.path.dirname(os.path.abspath(__file__))
POINT_TF = os.path.join(HERE, "tf_files", "rl_point.py")


def point_config(tmp_path, name="td3", namespaces=("p0",), **sections):
    values = {
        "seed": 3,
        "algorithm": {"name": name, "critic_hidden": [32, 32], "action_low": [-1.0], "action_high": [1.0]},
        "model": {"input_shapes": [[1]], "output_shape": [1], "hidden": [32, 32]},
        "learners": {"mode": "serial", "batch_size": 32, "learning_rate": 3e-3, "updates_per_step": 1},
        "replay": {"capacity": 5000, "min_size": 100},
        "actors": {"namespaces": list(namespaces)},
        "episodes": {"max_steps": 25, "log_csv": str(tmp_path / "episodes.csv"),
                     "eval_csv": str(tmp_path / "eval.csv")},
        "transfer": {"files": [POINT_TF], "watch": False, "params": {}},
        "checkpoint_path": str(tmp_path / "rl.pt"),
    }
    for key, value in sections.items():
        values.setdefault(key, {}).update(value)
    return load_config(values)


class PointWorlds:
    """One point world per namespace, lockstep: each command moves the point, then the next state comes."""

    def __init__(self, system, namespaces):
        self.system, self.adapter = system, system.adapter
        self.x = {ns: 0.0 for ns in namespaces}
        self.seq = {ns: 0 for ns in namespaces}
        self.commands = {ns: [] for ns in namespaces}
        for ns in namespaces:
            self.adapter.services[f"/{ns}/reset_point"] = (lambda ns=ns: self.x.__setitem__(ns, 0.0))
            self.adapter.listeners[f"/{ns}/point/cmd"].append(
                lambda msg, ns=ns: self.commands[ns].append(msg.vector.x))

    def publish(self, ns):
        self.seq[ns] += 1
        msg = Vector3Stamped(vector=Vector3(self.x[ns], 0.0, 0.0))
        msg.header.seq = self.seq[ns]
        msg.header.stamp.secs = self.seq[ns]
        assert self.adapter.deliver(f"/{ns}/point/state", msg) == 1

    def run(self, steps):
        for _ in range(steps):
            for ns in self.x:
                self.publish(ns)
                commands = self.commands[ns]
                assert len(commands) == 1, f"{ns}: {len(commands)} answers to one state (lockstep needs one)"
                self.x[ns] = max(-1.5, min(1.5, self.x[ns] + 0.2 * commands.pop()))


@pytest.fixture
def systems():
    started = []

    def make(config):
        system = System(config, FakeAdapter(), log=lambda line: None)
        system.start()
        started.append(system)
        return system

    yield make
    for system in started:
        system.shutdown()


def test_transitions_are_one_actors_steps_in_order(tmp_path, systems):
    system = systems(point_config(tmp_path, learners={"start_learning": False}))
    worlds = PointWorlds(system, ["p0"])
    worlds.run(60)
    state = system.replay.state_dict()
    # Within an episode, each transition's next observation is the next transition's observation.
    obs, next_obs = state["obs_0"][:, 0], state["next_obs_0"][:, 0]
    rewards = state["reward"][:, 0]
    chained = [torch.isclose(next_obs[i], obs[i + 1]) for i in range(len(obs) - 1)]
    assert sum(chained) >= len(chained) - 6  # the breaks are episode boundaries (a new goal)
    # The reward is -|x' - goal| = -|next observation|.
    assert torch.allclose(rewards, -next_obs.abs())
    assert system.status()["episodes"]["episodes"] >= 1
    assert all(call[0] == "/p0/reset_point" for call in system.adapter.calls)


class RealTimePointWorld:
    """One point world in real time: a state every ``period`` s stamped with the clock, the newest command
    applied at the next one, and a reset service that takes ``reset_s`` while the world steps on: the state it
    publishes meanwhile (the old episode's) reaches the actor after the reset returns, as a rospy subscriber
    queues a message that came during a callback."""

    def __init__(self, system, ns="p0", period=0.02, reset_s=0.03):
        self.system, self.adapter, self.ns = system, system.adapter, ns
        self.period, self.reset_s = period, reset_s
        self.x, self.command, self.seq = 0.0, 0.0, 0
        self.queued = []
        self.stale_stamps = []
        """Stamps of the states published during a reset, from before its teleport."""
        self.adapter.services[f"/{ns}/reset_point"] = self._reset
        self.adapter.listeners[f"/{ns}/point/cmd"].append(lambda msg: setattr(self, "command", msg.vector.x))

    def _state(self):
        self.seq += 1
        msg = Vector3Stamped(vector=Vector3(self.x, 0.0, 0.0))
        msg.header.seq = self.seq
        msg.header.stamp = rospy_time(time.perf_counter())
        return msg

    def _step(self):
        self.x = max(-1.5, min(1.5, self.x + 0.2 * self.command))

    def _reset(self):
        time.sleep(self.reset_s)  # the service call's round trip; the world goes on meanwhile
        self._step()
        stale = self._state()
        self.stale_stamps.append(stale.header.stamp.to_sec())
        self.queued.append(stale)
        self.x, self.command = 0.0, 0.0

    def run(self, steps):
        topic = f"/{self.ns}/point/state"
        for _ in range(steps):
            self._step()
            assert self.adapter.deliver(topic, self._state()) == 1
            while self.queued:
                self.adapter.deliver(topic, self.queued.pop(0))
            time.sleep(self.period)


def rospy_time(seconds):
    import rospy

    return rospy.Time.from_sec(seconds)


def test_a_state_a_real_time_world_published_during_a_reset_does_not_start_the_episode(tmp_path, systems):
    # Seen in rl_bag.test: the Husky's set_model_state call took 90 ms on a busy machine, the world published
    # the old episode's next state meanwhile, and that state (stamped after the reset's) became the new
    # episode's first: a transition across the teleport.
    system = systems(point_config(tmp_path, episodes={"max_steps": 12}, learners={"start_learning": False},
                                  replay={"min_size": 10000, "capacity": 10000}))
    starts = []
    system.episode_start_sinks.append(starts.append)
    world = RealTimePointWorld(system)
    world.run(150)
    state = system.replay.state_dict()
    obs, next_obs = state["obs_0"][:, 0], state["next_obs_0"][:, 0]
    assert len(world.stale_stamps) >= 6 and len(obs) > 100
    # Within an episode the goal is fixed and a step moves the point by 0.2 at most; across a teleport it
    # jumps back to 0 (the stale states of this run were up to 1.5 away).
    jumps = (next_obs - obs).abs()
    assert float(jumps.max()) <= 0.2 + 1e-5, f"{int((jumps > 0.2 + 1e-5).sum())} transitions across a reset"
    # The recorded starts say so too: a bag conversion skips the states stamped up to a start. (The first
    # reset runs at the first state, before the actor has seen the world's clock: it keeps that stamp.)
    for stale in world.stale_stamps[1:]:
        assert any(record.stamp >= stale for record in starts), f"no episode start stamped after {stale}"


def test_a_world_whose_time_went_back_is_a_new_world_and_gets_answers(tmp_path):
    # A respawned bullet_sim starts its clock at 0 again: each of its states looked older than the last reset
    # and went unanswered, so a lockstep world waited for good (and a real-time one until its time caught up).
    lines = []
    config = point_config(tmp_path, learners={"start_learning": False}, replay={"min_size": 10000, "capacity": 10000})
    system = System(config, FakeAdapter(), log=lambda line: None, warn=lines.append)
    system.start()
    try:
        PointWorlds(system, ["p0"]).run(40)
        stored, resets = len(system.replay), len(system.adapter.calls)
        world = PointWorlds(system, ["p0"])  # stamps 1, 2, ... again; run() asserts one answer to every state
        world.run(1)
        assert len(system.adapter.calls) == resets + 1  # its first state starts an episode: none spans both
        world.run(39)
        assert system.status()["episodes"]["world_restarts"] == 1
        assert len(system.replay) >= stored + 35
        assert any("time went back from 40.000 s to 1.000 s" in line for line in lines), lines
    finally:
        system.shutdown()


def test_time_limit_bootstraps_and_arrival_is_terminal(tmp_path, systems):
    # A huge step cost-free world: with random actions the time limit ends most episodes, arrivals some.
    system = systems(point_config(tmp_path, episodes={"max_steps": 10}, learners={"start_learning": False},
                                  replay={"min_size": 10000, "capacity": 10000}))
    PointWorlds(system, ["p0"]).run(400)
    state = system.replay.state_dict()
    terminal, next_obs = state["terminal"][:, 0], state["next_obs_0"][:, 0]
    assert terminal.sum() >= 1, "no arrival at all in 400 random steps"
    assert torch.all(next_obs[terminal == 1].abs() < 0.05)  # terminal only where the goal was reached
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    cut = [r for r in rows if r["terminal"] == "0"]
    assert cut and all(int(r["steps"]) == 10 for r in cut) and all(r["success"] == "0" for r in cut)
    assert all(r["success"] == "1" for r in rows if r["terminal"] == "1")
    # The last transition of a cut episode is stored with terminal 0: the learner bootstraps from it.
    assert len(terminal) - int(terminal.sum()) >= 9 * len(cut)


def test_nan_rewards_are_dropped_and_counted(tmp_path, systems):
    system = systems(point_config(tmp_path, transfer={"params": {"fail": "reward_nan"}},
                                  learners={"start_learning": False}))
    PointWorlds(system, ["p0"]).run(50)
    reasons = system.status()["rejected_reasons"]
    assert reasons.get("not_finite", 0) >= 8
    assert torch.isfinite(system.replay.state_dict()["reward"]).all()


def test_a_raising_reward_tf_is_recorded_and_the_actor_goes_on(tmp_path, systems):
    records = []
    config = point_config(tmp_path, transfer={"params": {"fail": "reward_raises"}}, learners={"start_learning": False})
    system = System(config, FakeAdapter(), report=records.append, log=lambda line: None)
    system.start()
    try:
        PointWorlds(system, ["p0"]).run(50)
        assert any(r.function == "closer" and r.line > 0 and "no reward today" in r.message for r in records)
        assert system.status()["rejected_reasons"].get("transfer_function_error", 0) >= 5
        assert len(system.replay) > 30  # the other transitions are stored
    finally:
        system.shutdown()


def test_a_failing_reset_ends_the_episode_and_is_tried_again(tmp_path, systems):
    records = []
    config = point_config(tmp_path, transfer={"params": {"fail": "reset"}}, episodes={"max_steps": 5},
                          learners={"start_learning": False})
    system = System(config, FakeAdapter(), report=records.append, log=lambda line: None)
    system.start()
    try:
        PointWorlds(system, ["p0"]).run(60)  # the lockstep world got an answer to every state
        summary = system.status()["episodes"]
        assert summary["resets_failed"] >= 3 and summary["episodes"] >= 3
        assert any(r.function == "new_goal" and "did not answer" in r.message for r in records)
    finally:
        system.shutdown()


def test_out_of_bound_actions_are_clipped_and_counted(tmp_path, systems):
    system = systems(point_config(tmp_path, actors={"exploration": [5.0]}, replay={"min_size": 1},
                                  episodes={"random_steps": 0}, learners={"start_learning": False}))
    worlds = PointWorlds(system, ["p0"])
    seen = []
    system.adapter.listeners["/p0/point/cmd"].append(lambda msg: seen.append(msg.vector.x))
    worlds.run(40)
    assert seen and max(abs(v) for v in seen) <= 1.0
    assert system.status()["episodes"]["actions_clipped"] >= 10


def test_evaluation_episodes_are_deterministic_and_not_stored(tmp_path, systems):
    system = systems(point_config(tmp_path, episodes={"eval_every_steps": 50, "eval_episodes": 2, "max_steps": 10},
                                  learners={"start_learning": False}))
    PointWorlds(system, ["p0"]).run(150)
    rows = list(csv.DictReader(open(tmp_path / "eval.csv")))
    assert rows and all(int(r["episodes"]) == 2 for r in rows)
    # No exploration, frozen parameters: every evaluation gives the same returns.
    assert len({r["mean_return"] for r in rows}) == 1
    episodes = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    training_steps = sum(int(r["steps"]) for r in episodes if r["evaluation"] == "0")
    assert system.replay.counts()["inserted"] <= training_steps


def test_rl_checkpoint_round_trip_keeps_every_network_and_the_transitions(tmp_path, systems):
    system = systems(point_config(tmp_path, name="sac"))
    PointWorlds(system, ["p0"]).run(150)
    path = system.save()
    other = systems(point_config(tmp_path, name="sac", learners={"start_learning": False}))
    other.load(path)
    for key, value in system.algorithm.state_dict().items():
        assert torch.equal(value, other.algorithm.state_dict()[key]), key
    assert torch.equal(system.replay.state_dict()["next_obs_0"], other.replay.state_dict()["next_obs_0"])
    states = other.learners.get_states()
    assert set(states[0]["optimizers"]) == {"policy", "critic", "temperature"}
    wrong = systems(point_config(tmp_path, name="td3", learners={"start_learning": False}))
    with pytest.raises(ValueError, match="algorithm.name is 'sac' in the checkpoint"):
        wrong.load(path)


def test_rl_config_errors_name_the_key(tmp_path):
    with pytest.raises(ConfigError, match="algorithm.name"):
        point_config(tmp_path, algorithm={"name": "ppo"})
    with pytest.raises(ConfigError, match="algorithm.action_low"):
        point_config(tmp_path, algorithm={"action_low": [-1.0, -1.0]})
    with pytest.raises(ConfigError, match="actors.exploration"):
        point_config(tmp_path, actors={"exploration": [0.1, 0.2]})


LEARN_STEPS = 1200
"""Environment steps of both actors together (one update each) after which TD3 and SAC have learned the
point task below; the evaluation starts at the first episode boundary after them."""


@pytest.mark.parametrize("name", ["td3", "sac"])
def test_rule_learns_the_point_task_with_two_actors(tmp_path, systems, name):
    """Two actor-world pairs with their own exploration scales feed one replay; after LEARN_STEPS steps the
    deterministic policy reaches both held-out goals."""
    scales = [0.1, 0.3] if name == "td3" else [1.0, 0.5]
    system = systems(point_config(tmp_path, name=name, namespaces=("p0", "p1"), actors={"exploration": scales},
                                  episodes={"eval_every_steps": LEARN_STEPS, "eval_episodes": 2}))
    PointWorlds(system, ["p0", "p1"]).run(LEARN_STEPS)  # states per world; resets take some
    evaluations = system.episode_stats.evaluations
    assert evaluations, "no evaluation ran"
    assert evaluations[-1].success_rate == 1.0, f"{name}: {evaluations[-1]}"


def test_rate_limiter_holds_one_update_per_transition_from_both_sides(tmp_path):
    """A thread learner paced at one update per transition beyond min_size, and actors that wait when it lags:
    after the run the updates are the transitions beyond min_size, give or take the allowed lag."""
    config = point_config(tmp_path, learners={"mode": "thread", "updates_per_sample": 1.0, "max_update_lag": 4,
                                               "max_wait_s": 5.0}, replay={"min_size": 50})
    system = System(config, FakeAdapter(), log=lambda line: None)
    system.start()
    try:
        PointWorlds(system, ["p0"]).run(400)
        inserted = system.replay.counts()["inserted"]
        updates = sum(s["updates"] for s in system.learner_stats())
        assert system.status()["episodes"]["actor_wait_timeouts"] == 0
        assert inserted > 200
        assert inserted - 50 - 4 - 1 <= updates <= inserted - 50 + 1
        # where the learner's time went, as ~learner_stats publishes it (idle until min_size; paced or not,
        # as the thread's share of the interpreter lock has it)
        (stats,) = system.learner_stats()
        assert stats["update_s"] > 0 and stats["sample_s"] > 0 and stats["publish_s"] > 0 and stats["idle_s"] > 0
        parts = sum(stats[k] for k in ("sample_s", "update_s", "publish_s", "paced_s", "idle_s"))
        # LOOP_S is set at the top of each turn: a running learner's current turn is not in it yet
        assert stats["loop_s"] >= parts - 0.5
        assert system.status()["episodes"]["actor_wait_s"] >= 0.0
    finally:
        system.shutdown()


def test_rate_limiter_sums_the_seconds_actors_waited():
    """A wait that the learners never end lasts max_wait_s and counts a timeout; one they end at once adds
    next to nothing; a lag within max_lag is no wait."""
    from types import SimpleNamespace

    from tf_node.core.rl_actor import RateLimiter

    replay = SimpleNamespace(inserted=100, min_size=10, ready=True)
    updates = [0]
    limiter = RateLimiter(replay, lambda: updates[0], lambda: True, ratio=1.0, max_lag=4, max_wait_s=0.05)
    limiter.wait()  # lag 90
    assert (limiter.waits, limiter.timeouts) == (1, 1) and limiter.wait_s >= 0.05
    first = limiter.wait_s
    updates[0] = 88  # lag 2: no wait
    limiter.wait()
    assert (limiter.waits, limiter.wait_s) == (1, first)


def test_rate_limiter_counts_the_rows_a_busy_replay_held_back(tmp_path):
    """Every other store finds the replay's lock taken (a learner sampling), so rows reach it two at a time:
    the lag right after any store still stays within max_update_lag + 1 for the one actor."""
    config = point_config(tmp_path, learners={"mode": "thread", "updates_per_sample": 1.0, "max_update_lag": 4,
                                               "max_wait_s": 5.0}, replay={"min_size": 50})
    system = System(config, FakeAdapter(), log=lambda line: None)
    system.start()
    replay, lags, tries = system.replay, [], [0]
    try_add_many, insert = replay.try_add_many, replay._insert

    def busy_every_other(rows):
        tries[0] += 1
        return False if tries[0] % 2 else try_add_many(rows)

    def insert_and_measure(row):
        insert(row)
        if replay.ready:
            lags.append(replay.inserted - 50 - sum(s["updates"] for s in system.learner_stats()))

    replay.try_add_many, replay._insert = busy_every_other, insert_and_measure
    try:
        PointWorlds(system, ["p0"]).run(300)
        assert system.status()["episodes"]["actor_wait_timeouts"] == 0
        assert len(lags) > 150 and max(lags) <= 4 + 1, f"lag after a store reached {max(lags)}"
    finally:
        system.shutdown()


def test_offline_stage_trains_an_rl_rule_on_recorded_transitions(tmp_path, systems):
    """Random transitions of the point task in an .npz (the replay's columns); TD3 trained offline on them
    reaches both held-out goals without a single online update."""
    generator = np.random.default_rng(0)
    obs = generator.uniform(-1.5, 1.5, (4000, 1)).astype(np.float32)
    action = generator.uniform(-1, 1, (4000, 1)).astype(np.float32)
    next_obs = obs + 0.2 * action
    terminal = (np.abs(next_obs) < 0.05).astype(np.float32)
    path = tmp_path / "transitions.npz"
    np.savez(path, obs_0=obs, action=action, reward=-np.abs(next_obs), next_obs_0=next_obs, terminal=terminal)
    config = point_config(tmp_path, offline={"enabled": True, "dataset": str(path), "max_updates": 1500,
                                             "batch_size": 64, "max_epochs": 0, "log_csv": str(tmp_path / "off.csv")},
                          learners={"start_learning": False}, replay={"min_size": 10},
                          episodes={"eval_every_steps": 1, "eval_episodes": 2})
    system = System(config, FakeAdapter(), log=lambda line: None)
    report = system.run_offline()
    assert report.updates == 1500 and report.stop_reason == "max_updates"
    system.start()
    try:
        PointWorlds(system, ["p0"]).run(60)
        assert system.episode_stats.evaluations and system.episode_stats.evaluations[0].success_rate == 1.0
        assert sum(s["updates"] for s in system.learner_stats()) == 0  # learning stayed off online
        assert len(list(csv.reader(open(tmp_path / "off.csv")))) > 5
    finally:
        system.shutdown()


def test_offline_transitions_are_checked(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, obs_0=np.zeros((5, 1)), action=np.full((5, 1), 3.0), reward=np.zeros((5, 1)),
             next_obs_0=np.zeros((5, 1)), terminal=np.zeros((5, 1)))
    config = point_config(tmp_path, offline={"enabled": True, "dataset": str(path), "max_updates": 10})
    with pytest.raises(ValueError, match="action values outside"):
        System(config, FakeAdapter(), log=lambda line: None).run_offline()
    np.savez(path, obs_0=np.zeros((5, 1)), action=np.zeros((5, 1)))
    with pytest.raises(ValueError, match="missing reward"):
        System(config, FakeAdapter(), log=lambda line: None).run_offline()


def test_an_evaluation_judges_the_policy_of_its_start(tmp_path, systems):
    """While actor 0 evaluates, actor 1 and the learner go on; actor 0's snapshot stays, and the evaluation's
    point is at the env steps of its start."""
    system = systems(point_config(tmp_path, namespaces=("p0", "p1"), replay={"min_size": 20},
                                  episodes={"eval_every_steps": 150, "eval_episodes": 3, "max_steps": 10}))
    versions = []
    system.episode_sinks.append(lambda record: record.evaluation and versions.append(
        (system.actors[0]._evaluation_started_at, system.actors[0].parameters.version)))
    PointWorlds(system, ["p0", "p1"]).run(400)
    by_start = {}
    for start, version in versions:
        by_start.setdefault(start, set()).add(version)
    assert len(by_start) >= 2 and all(len(v) == 1 for v in by_start.values()), by_start
    points = [e.env_steps for e in system.episode_stats.evaluations]
    assert points == sorted(by_start)[:len(points)]
    assert all(p % 150 <= 2 * 10 for p in points)  # due at a multiple, started at actor 0's next episode end

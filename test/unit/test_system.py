"""System end to end with FakeAdapter: the demo's transfer functions, learning, checkpoints, bad input, config.

The world is played by the test: each step delivers a stamped state on demo/state, then the supervising
signal A @ state on demo/target with the same stamp (what scripts/demo_world does over ROS).
"""
import os
import threading
import time

import pytest
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped
from std_msgs.msg import Float64

from tf_node.config import TRANSFER_DIR, ConfigError, load_config
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter

A = torch.tensor([[0.5, -0.3, 0.2], [0.1, 0.8, -0.4], [-0.6, 0.2, 0.3]])
STATE, TARGET, ACTION = "/demo/state", "/demo/target", "/demo/action"


def make_config(tmp_path, mode="serial", count=1, min_size=32, files=("demo_linear.py",), **learner):
    learners = dict(count=count, mode=mode, batch_size=16, learning_rate=3e-3, updates_per_step=2)
    learners.update(learner)
    return load_config({
        "seed": 0,
        "model": {"input_shapes": [[3]], "output_shape": [3], "hidden": [32, 32]},
        "learners": learners,
        "replay": {"capacity": 1000, "min_size": min_size},
        "transfer": {"files": list(files), "watch": False, "params": {"action_scale": 1.0}},
        "checkpoint_path": str(tmp_path / "checkpoint.pt"),
    })


class World:
    def __init__(self, system, seed=0):
        self.system = system
        self.adapter = system.adapter
        self.generator = torch.Generator().manual_seed(seed)
        self.stamp = 0

    def message(self, values, stamp):
        msg = Vector3Stamped(vector=Vector3(*(float(v) for v in values)))
        msg.header.stamp.secs = stamp
        return msg

    def step(self, with_target=True):
        self.stamp += 1
        x = torch.rand(3, generator=self.generator) * 2 - 1
        assert self.adapter.deliver(STATE, self.message(x, self.stamp)) == 1
        if with_target:
            assert self.adapter.deliver(TARGET, self.message(A @ x, self.stamp)) == 1
        return x

    def run(self, steps, **kwargs):
        for _ in range(steps):
            self.step(**kwargs)


def start(config, adapter=None):
    system = System(config, adapter or FakeAdapter(), log=lambda line: None)
    system.start()
    return system


@pytest.fixture
def systems():
    """Every System a test starts is shut down, even when the test fails."""
    started = []

    def make(config, adapter=None):
        system = start(config, adapter)
        started.append(system)
        return system

    yield make
    for system in started:
        system.shutdown()


TEST_X = torch.rand(200, 3, generator=torch.Generator().manual_seed(42)) * 2 - 1


def actor_mse(system):
    model = system.actors[0].parameters.model
    with torch.no_grad():
        return float(((model(TEST_X) - TEST_X @ A.T) ** 2).mean())


def learner_mse(system):
    with torch.no_grad():
        return float(((system.model(TEST_X) - TEST_X @ A.T) ** 2).mean())


# -- serial mode -------------------------------------------------------------------------------------------
def test_serial_system_learns_the_demo_map_and_answers_every_state_once(tmp_path, systems):
    system = systems(make_config(tmp_path))
    world = World(system)
    assert system.status()["phase"] == "running"
    assert sorted(system.adapter.subscribed_topics()) == [STATE, TARGET]
    before = actor_mse(system)
    world.run(700)
    after = actor_mse(system)
    assert after < before / 10, (before, after)
    actions = system.adapter.published(ACTION)
    assert [a.header.stamp.secs for a in actions] == list(range(1, 701))
    status = system.status()
    assert status["actor_steps"] == 700 and status["samples_rejected"] == 0
    assert status["replay"]["size"] == 700
    assert status["learner_updates"] == 2 * (700 - 32)  # from the step after the 32nd pair
    assert status["parameter_version"] == status["learner_updates"]
    assert status["flawed"] == []


def test_action_is_the_actor_model_output(tmp_path, systems):
    system = systems(make_config(tmp_path))
    x = World(system).step(with_target=False)
    (action,) = system.adapter.published(ACTION)
    with torch.no_grad():
        expected = system.actors[0].parameters.model(x.unsqueeze(0))[0]
    assert [action.vector.x, action.vector.y, action.vector.z] == pytest.approx(expected.tolist(), rel=1e-5)


def test_learning_starts_only_after_min_size(tmp_path, systems):
    system = systems(make_config(tmp_path, min_size=20))
    world = World(system)
    world.run(19)
    assert system.status()["learner_updates"] == 0 and system.store.version == 0
    world.run(1)  # the 20th pair is stored when its target arrives; the learner steps at the next state
    world.step(with_target=False)
    assert system.status()["learner_updates"] == 2 and system.store.version == 2


def test_stop_and_start_learning(tmp_path, systems):
    system = systems(make_config(tmp_path, min_size=5))
    world = World(system)
    world.run(10)
    updates = system.status()["learner_updates"]
    assert updates > 0
    system.set_learning(False)
    assert not system.status()["learning"]
    world.run(10)
    assert system.status()["learner_updates"] == updates
    assert system.status()["replay"]["size"] == 20  # the actors keep acting and storing
    system.set_learning(True)
    world.run(3)
    assert system.status()["learner_updates"] == updates + 6


def test_start_learning_false_in_the_config(tmp_path, systems):
    system = systems(make_config(tmp_path, min_size=1, start_learning=False))
    World(system).run(10)
    assert system.status()["learner_updates"] == 0 and len(system.adapter.published(ACTION)) == 10


# -- checkpoints -------------------------------------------------------------------------------------------
def _optimizer_tensors(system):
    (state,) = system.learners.get_states()
    return state["updates"], {(k, name): v for k, s in state["optimizers"]["model"]["state"].items()
                              for name, v in s.items() if isinstance(v, torch.Tensor)}


def test_save_load_round_trip_into_a_fresh_system(tmp_path, systems):
    config = make_config(tmp_path, min_size=10)
    system = systems(config)
    World(system).run(60)
    path = system.save()
    assert path == str(tmp_path / "checkpoint.pt")
    assert sorted(os.listdir(tmp_path)) == ["checkpoint.pt"]  # no temp file left

    fresh = systems(make_config(tmp_path, min_size=10))
    assert any(not torch.equal(a, b) for a, b in zip(fresh.model.state_dict().values(),
                                                     system.model.state_dict().values()))
    assert fresh.load(path) == system.store.version
    for key, value in system.model.state_dict().items():
        assert torch.equal(fresh.model.state_dict()[key], value), key
    assert fresh.store.version == system.store.version > 0
    assert actor_mse(fresh) == pytest.approx(learner_mse(system), rel=1e-6)  # the actors were refreshed
    saved, restored = system.replay.state_dict(), fresh.replay.state_dict()
    assert saved.keys() == restored.keys()
    for key in saved:
        assert torch.equal(saved[key], restored[key]), key
    updates, tensors = _optimizer_tensors(system)
    fresh_updates, fresh_tensors = _optimizer_tensors(fresh)
    assert fresh_updates == updates > 0 and tensors.keys() == fresh_tensors.keys() and tensors
    for key in tensors:
        assert torch.equal(tensors[key], fresh_tensors[key]), key
    # Both continue identically: same replay, same optimizer state, same parameters.
    fresh.learners._serial[0].generator.set_state(system.learners._serial[0].generator.get_state())
    World(system, seed=5).run(5)
    World(fresh, seed=5).run(5)
    for key, value in system.model.state_dict().items():
        assert torch.allclose(fresh.model.state_dict()[key], value, atol=1e-6), key


def test_failing_save_leaves_the_old_checkpoint_intact(tmp_path, systems, monkeypatch):
    system = systems(make_config(tmp_path, min_size=5))
    World(system).run(10)
    path = system.save()
    with open(path, "rb") as stream:
        old = stream.read()
    World(system).run(10)

    def broken_save(obj, stream, *args, **kwargs):
        stream.write(b"half a checkpoint")
        raise OSError("disk full")

    monkeypatch.setattr(torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        system.save()
    with open(path, "rb") as stream:
        assert stream.read() == old
    assert sorted(os.listdir(tmp_path)) == ["checkpoint.pt"]
    monkeypatch.undo()
    assert World(system).step() is not None  # the system keeps acting
    system.save()
    assert sorted(os.listdir(tmp_path)) == ["checkpoint.pt"]


def test_load_of_a_checkpoint_with_other_model_shapes_fails_clearly(tmp_path, systems):
    system = systems(make_config(tmp_path, min_size=5))
    World(system).run(10)
    path = system.save()
    other_config = make_config(tmp_path, min_size=5)
    other_config.model.input_shapes = [[4]]
    other = systems(other_config)
    with pytest.raises(ValueError, match=r"model.input_shapes is \[\[3\]\] in the checkpoint, \[\[4\]\] here"):
        other.load(path)
    wider_config = make_config(tmp_path, min_size=5)
    wider_config.model.hidden = [16, 32]
    wider = systems(wider_config)
    before = {k: v.clone() for k, v in wider.model.state_dict().items()}
    with pytest.raises(ValueError, match=r"checkpoint.pt: model tensor layers.0.bias is \(32,\) in the "
                                         r"checkpoint, \(16,\) here"):
        wider.load(path)
    for key, value in wider.model.state_dict().items():  # a failed load changes nothing
        assert torch.equal(before[key], value), key
    assert wider.store.version == 0


def test_load_of_a_missing_checkpoint(tmp_path, systems):
    system = systems(make_config(tmp_path))
    with pytest.raises(FileNotFoundError, match="nothing.pt"):
        system.load(str(tmp_path / "nothing.pt"))


# -- bad input ------------------------------------------------------------------------------------------------
def test_bad_input_is_dropped_counted_and_the_system_keeps_acting(tmp_path, systems):
    source = open(os.path.join(TRANSFER_DIR, "demo_linear.py")).read()
    marker = "    v = msg.vector\n    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor"
    assert marker in source
    path = tmp_path / "demo_shapes.py"
    path.write_text(source.replace(marker, "    v = msg.vector\n    if v.z == 99:\n        return torch.tensor([v.x, v.y])\n"
                                           "    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor"))
    reports = []
    config = make_config(tmp_path, min_size=5, files=(str(path),))
    system = System(config, FakeAdapter(), report=reports.append, log=lambda line: None)
    system.start()
    try:
        world = World(system)
        world.run(5)
        adapter = system.adapter
        adapter.deliver(STATE, world.message([float("nan"), 0.0, 0.0], 100))
        adapter.deliver(STATE, Float64(1.0))
        adapter.deliver(STATE, world.message([1.0, 2.0, 99.0], 101))
        adapter.deliver(TARGET, world.message([float("inf"), 0.0, 0.0], 3))
        world.run(5)
        status = system.status()
        assert status["rejected_reasons"] == {"not_finite": 2, "wrong_message_type": 1, "wrong_shape": 1}
        assert status["samples_rejected"] == 4
        assert status["actor_steps"] == 10 and len(adapter.published(ACTION)) == 10
        assert status["replay"]["size"] == 10 and status["learner_updates"] > 0
        assert {r.severity for r in reports} == {"warning"} and len(reports) == 3  # first of each reason
    finally:
        system.shutdown()


# -- config errors ------------------------------------------------------------------------------------------
def test_config_errors_name_the_culprit(tmp_path):
    with pytest.raises(ConfigError, match="no_such_tf.py"):
        System(make_config(tmp_path, files=("no_such_tf.py",)), FakeAdapter(), log=lambda line: None)
    config = make_config(tmp_path)
    config.model.kind = "no_such_kind"
    with pytest.raises(ConfigError, match="no_such_kind"):
        System(config, FakeAdapter(), log=lambda line: None)
    with pytest.raises(ConfigError, match="unknown key learners.learning_rat\\b"):
        load_config({"learners": {"learning_rat": 0.1}})
    with pytest.raises(ConfigError, match="unknown key.*sed"):
        load_config({"sed": 0})
    with pytest.raises(ConfigError, match="learners.mode"):
        load_config({"learners": {"mode": "fibers"}})


# -- thread and process modes ---------------------------------------------------------------------------------
def _drive_until(system, world, updates, deadline_s):
    deadline = time.monotonic() + deadline_s
    while time.monotonic() < deadline:
        world.run(10)
        if system.status()["learner_updates"] >= updates:
            return
        time.sleep(0.005)
    raise AssertionError(f"only {system.status()['learner_updates']} updates in {deadline_s} s: {system.status()}")


@pytest.mark.filterwarnings("error::pytest.PytestUnhandledThreadExceptionWarning")
def test_thread_mode_with_two_learners_learns(tmp_path, systems):
    system = systems(make_config(tmp_path, mode="thread", count=2, min_size=50))
    world = World(system)
    before = learner_mse(system)
    world.run(50)
    _drive_until(system, world, 1500, 60.0)
    world.run(1)  # the actor refreshes its copy
    assert system.learners.alive() == [True, True]
    assert all(s["updates"] > 0 for s in system.learner_stats())
    after = actor_mse(system)
    assert after < before / 10, (before, after)
    assert system.status()["samples_rejected"] == 0


def test_process_mode_learns_and_saves(tmp_path, systems):
    system = systems(make_config(tmp_path, mode="process", count=1, min_size=50, max_updates_per_s=2000.0))
    world = World(system)
    before = learner_mse(system)
    world.run(50)
    _drive_until(system, world, 1500, 60.0)
    world.run(1)
    assert system.learners.alive() == [True]
    after = actor_mse(system)
    assert after < before / 10, (before, after)
    path = system.save(str(tmp_path / "process.pt"))
    state = torch.load(path, weights_only=True)
    assert state["learners"][0]["updates"] >= 1500
    # The learner process keeps learning after the save: the version only moves on.
    assert 1500 <= state["parameter_version"] <= system.store.version


def test_actor_keeps_samples_while_a_learner_holds_the_replay_lock(tmp_path):
    from std_msgs.msg import Float32MultiArray

    # bench_loop.py's supervisor reads the world-state message itself: the pair is complete in the actor.
    system = System(make_config(tmp_path, count=0, files=("bench_loop.py",)), FakeAdapter(), log=lambda m: None)
    system.start()
    state = Float32MultiArray(data=[0.1, 0.2, 0.3])
    system.replay._lock.acquire()  # as a learner process does while it samples
    try:
        assert system.adapter.deliver("/bench/state", state) == 1
        assert len(system.replay) == 0 and len(system.actors[0]._backlog) == 1
        assert len(system.adapter.published("/bench/action")) == 1  # the action went out all the same
    finally:
        system.replay._lock.release()
    system.adapter.deliver("/bench/state", state)
    assert len(system.replay) == 2 and not system.actors[0]._backlog
    system.shutdown()


def test_supervisor_topic_never_waits_for_a_held_replay_lock(tmp_path):
    # demo_linear.py: the target comes on its own topic and is paired by stamp in the supervisor's thread.
    system = System(make_config(tmp_path, count=0), FakeAdapter(), log=lambda m: None)
    system.start()
    world = World(system)
    system.replay._lock.acquire()  # as a learner process does while it samples
    try:
        # state + target: the pair completes in on_supervisor, in a thread here, so that blocking fails
        stepper = threading.Thread(target=world.step, daemon=True)
        stepper.start()
        stepper.join(5.0)
        assert not stepper.is_alive(), "the supervisor path waited for the replay lock"
        assert len(system.replay) == 0 and len(system.actors[0]._backlog) == 1
    finally:
        system.replay._lock.release()
    world.step()
    assert len(system.replay) == 2 and not system.actors[0]._backlog
    system.shutdown()


def test_a_checkpoint_holds_the_samples_an_actor_kept_back(tmp_path):
    from std_msgs.msg import Float32MultiArray

    system = System(make_config(tmp_path, count=0, files=("bench_loop.py",)), FakeAdapter(), log=lambda m: None)
    system.start()
    system.replay._lock.acquire()
    try:
        system.adapter.deliver("/bench/state", Float32MultiArray(data=[0.1, 0.2, 0.3]))
    finally:
        system.replay._lock.release()
    assert len(system.actors[0]._backlog) == 1
    path = system.save(str(tmp_path / "backlog.pt"))
    assert not system.actors[0]._backlog
    state = torch.load(path, weights_only=True)
    assert state["replay"]["input_0"].tolist() == [pytest.approx([0.1, 0.2, 0.3])]
    system.shutdown()


def test_a_watched_edit_is_logged_once_when_broken_and_once_when_reloaded(tmp_path):
    # The flawed file goes to the report (~tf_errors and the node's error log line) and to no other log line;
    # the fixed file's reload is said in the log, with the functions now running.
    import shutil

    from tf_node.composition import resolve_transfer_file
    from tf_node.testing.fakes import FakeAdapter

    tf_file = tmp_path / "demo_linear.py"
    config = make_config(tmp_path, files=(str(tf_file),))
    shutil.copy(resolve_transfer_file("demo_linear.py", config), tf_file)
    config.transfer.watch, config.transfer.watch_period_s = True, 0.0
    lines, reports = [], []
    system = System(config, FakeAdapter(), report=reports.append, log=lines.append)
    system.start()
    try:
        good = tf_file.read_text()
        before = len(lines)
        tf_file.write_text(good + "\ndef broken(:\n")
        os.utime(tf_file, (1, 1))
        system.poll()
        assert len(reports) == 1 and "SyntaxError" in reports[0].message, reports
        assert lines[before:] == [], "a flawed file is reported, not logged again"
        tf_file.write_text(good)
        os.utime(tf_file, (2, 2))
        system.poll()
        (line,) = lines[before:]
        assert line.startswith("transfer functions: reloaded demo_linear.py: demo_linear.py:")
    finally:
        system.shutdown()

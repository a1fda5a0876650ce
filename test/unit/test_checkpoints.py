"""Automatic checkpoints (rotation, CRC in the name, the writer process, ``load_checkpoint: auto``) and the
supervised learners (a killed learner restarted with the checkpoint's optimizer, one dying too often left
stopped), through the System with the fake adapter: no master."""
import os
import signal
import time

import pytest
import torch

from tf_node.core import checkpoints
from tf_node.core.learner import Learner
from test_system import World, make_config, start


def _auto_config(tmp_path, **overrides):
    config = make_config(tmp_path, min_size=10, **overrides.pop("learners", {}))
    config.checkpoint_every_s = overrides.pop("every", 3600.0)  # the tests trigger each checkpoint themselves
    config.checkpoint_keep = overrides.pop("keep", 2)
    for key, value in overrides.items():
        setattr(config, key, value)
    return config


def test_rotation_keeps_the_newest_and_the_crc_in_the_name_finds_a_flipped_byte(tmp_path):
    base = str(tmp_path / "run.pt")
    for sequence in range(1, 5):
        path = str(tmp_path / f"tmp{sequence}.pt")
        crc = checkpoints.write_atomically({"format": 1, "n": torch.full((100,), float(sequence))}, path)
        assert crc == checkpoints.file_crc32(path)
        os.replace(path, checkpoints.auto_path(base, sequence, crc))
    assert checkpoints.next_auto_sequence(base) == 5
    removed = checkpoints.rotate(base, 2)
    assert [checkpoints.AUTO_PATTERN.search(p).group(1) for p in removed] == ["000001", "000002"]
    files = [p for _, p in checkpoints.auto_files(base)]
    assert len(files) == 2 and checkpoints.newest_first(base) == files[::-1]
    checkpoints.check_file(files[-1])
    with open(files[-1], "r+b") as stream:  # one byte in the middle: torch.load would not notice
        stream.seek(os.path.getsize(files[-1]) // 2)
        byte = stream.read(1)
        stream.seek(-1, os.SEEK_CUR)
        stream.write(bytes([byte[0] ^ 0xFF]))
    with pytest.raises(ValueError, match="corrupt"):
        checkpoints.check_file(files[-1])


def test_a_packed_state_is_freed_when_dropped_without_waiting_for_the_garbage_collector():
    # Each checkpoint passes the learners' packed states around; one kept alive by a reference cycle until a
    # collection is a shared-memory file descriptor open in the node (the soak's climbing descriptor count).
    import gc
    import weakref

    state = {"state": {0: {"exp_avg": torch.ones(3, 2), "step": torch.tensor(4.0)}}, "lr": [1e-3, (2, 3)]}
    gc.disable()
    try:
        packed = checkpoints.pack_state(state)
        flat = weakref.ref(packed[0])
        views = checkpoints.unpack_state(packed)
        assert torch.equal(views["state"][0]["exp_avg"], state["state"][0]["exp_avg"])
        assert views["lr"] == [1e-3, (2, 3)]
        del packed, views
        assert flat() is None, "the packed tensor outlived its last reference"
    finally:
        gc.enable()


def test_auto_checkpoints_resume_from_the_newest_valid_one(tmp_path):
    system = start(_auto_config(tmp_path, keep=2))
    try:
        world = World(system)
        versions, paths = [], []
        for _ in range(3):
            world.run(40)
            paths.append(system.checkpointer.checkpoint_once())
            versions.append(torch.load(paths[-1], weights_only=True)["parameter_version"])
        assert system.status()["checkpoints"]["written"] == 3
        # Keep-last-2: the first is gone, and only automatic files and no temp files are in the folder.
        assert sorted(os.listdir(tmp_path)) == sorted(os.path.basename(p) for p in paths[1:])
        replay = system.replay.state_dict()
    finally:
        system.shutdown()

    resumed = start(_auto_config(tmp_path, load_checkpoint="auto"))
    try:
        assert resumed.loaded_checkpoint == paths[-1]
        assert resumed.store.version == versions[-1] > versions[0]
        restored = resumed.replay.state_dict()
        assert len(restored["target"]) == len(replay["target"]) > 0
        assert torch.equal(restored["target"], replay["target"])  # the replay is back, in order
    finally:
        resumed.shutdown()

    # A truncated newest file: named in the log, the one before it is used.
    with open(paths[-1], "r+b") as stream:
        stream.truncate(os.path.getsize(paths[-1]) // 2)
    warnings = []
    config = _auto_config(tmp_path, load_checkpoint="auto")
    from tf_node.system import System
    from tf_node.testing.fakes import FakeAdapter
    fallback = System(config, FakeAdapter(), log=lambda line: None, warn=warnings.append)
    fallback.start()
    try:
        assert fallback.loaded_checkpoint == paths[-2]
        assert fallback.store.version == versions[-2]
        assert any(paths[-1] in line for line in warnings), warnings
        assert fallback.checkpoint_problems and paths[-1] in fallback.checkpoint_problems[0]
    finally:
        fallback.shutdown()


def test_ctrl_c_to_the_nodes_group_while_the_writer_starts_does_not_kill_it(tmp_path):
    # roslaunch stops a node with SIGINT to its whole process group. A writer spawned the plain way took it
    # during its seconds of imports and died, with a traceback, and the checkpoint waited for its hello.
    import threading

    system = start(_auto_config(tmp_path))
    try:
        World(system).run(40)
        checkpointer, result = system.checkpointer, {}
        saver = threading.Thread(target=lambda: result.update(path=checkpointer.checkpoint_once()))
        saver.start()
        deadline = time.monotonic() + 30
        while checkpointer._process is None and time.monotonic() < deadline:
            time.sleep(0.001)
        os.kill(checkpointer._process.pid, signal.SIGINT)  # at once, as the writer starts
        saver.join(60)
        assert not saver.is_alive() and os.path.isfile(result["path"])
        assert checkpointer._process.is_alive()
    finally:
        system.shutdown()


def test_auto_without_any_checkpoint_starts_fresh(tmp_path):
    system = start(_auto_config(tmp_path, load_checkpoint="auto"))
    try:
        assert system.loaded_checkpoint == "" and system.store.version == 0
        assert World(system).step() is not None
    finally:
        system.shutdown()


def _adam_state(state):
    return {(k, name): v.clone() for k, s in state["optimizers"]["model"]["state"].items()
            for name, v in s.items() if isinstance(v, torch.Tensor) and v.dim() > 0}


def test_a_killed_learner_process_is_restarted_with_the_checkpoint_optimizer(tmp_path):
    config = _auto_config(tmp_path, learners=dict(mode="process", count=1, max_updates_per_s=1000.0))
    system = start(config)
    try:
        world = World(system)
        world.run(50)
        deadline = time.monotonic() + 60
        while system.learner_stats()[0]["updates"] < 200 and time.monotonic() < deadline:
            world.run(5)
            time.sleep(0.01)
        system.checkpointer.checkpoint_once()
        saved = _adam_state(system.learners.checkpoint_states[0])
        system.set_learning(False)  # nothing changes the optimizer between the kill and the check
        with system.learners.held():
            pass  # an update already under way when learning stopped has published its version by now
        version = system.store.version
        pid = system.learners._workers[0].pid
        os.kill(pid, signal.SIGKILL)
        killed = time.monotonic()
        steps_before = system.actor_steps
        while system.learners.restarts[0] < 1 and time.monotonic() - killed < 10:
            world.run(1)  # the actors never stop
            time.sleep(0.005)
        assert system.learners.restarts[0] == 1
        assert time.monotonic() - killed < 2.0, system.learners.restart_seconds
        assert system.actor_steps > steps_before
        assert system.learners.alive() == [True] and system.learners._workers[0].pid != pid
        restored = _adam_state(system.learners.get_states()[0])
        assert saved.keys() == restored.keys() and saved
        for key in saved:
            assert torch.equal(saved[key], restored[key]), key
        assert system.store.version == version  # the current parameters, not the checkpoint's
        system.set_learning(True)
        updates = system.learner_stats()[0]["updates"]
        deadline = time.monotonic() + 30
        while system.learner_stats()[0]["updates"] <= updates and time.monotonic() < deadline:
            world.run(2)
            time.sleep(0.01)
        assert system.learner_stats()[0]["updates"] > updates  # and it learns again
        assert system.status()["learner_restarts"] == [1]
    finally:
        system.shutdown()


def test_a_checkpoint_asked_while_a_killed_learner_restarts_waits_for_it(tmp_path):
    # fault_learner_kill.test logged "automatic checkpoint failed: BrokenPipeError": the checkpoint held the
    # learners while one was dead and not yet restarted, and the save waited a whole period for its next try.
    # A slow supervisor (1 s) keeps the learner dead long enough for the request to come first.
    config = _auto_config(tmp_path, learners=dict(mode="process", count=1, max_updates_per_s=1000.0,
                                                  supervise_period_s=1.0))
    system = start(config)
    try:
        World(system).run(50)
        system.checkpointer.checkpoint_once()
        pid = system.learners._workers[0].pid
        os.kill(pid, signal.SIGKILL)
        deadline = time.monotonic() + 5
        while system.learners.alive() != [False] and time.monotonic() < deadline:
            time.sleep(0.005)
        assert system.learners.alive() == [False] and system.learners.restarts[0] == 0
        path = system.checkpointer.checkpoint_once()
        assert system.learners.restarts[0] == 1 and system.learners._workers[0].pid != pid
        assert os.path.isfile(path) and system.checkpointer.written == 2
    finally:
        system.shutdown()


# The thread learner's death is the point: its traceback is expected, not a warning about the test.
@pytest.mark.filterwarnings("ignore::pytest.PytestUnhandledThreadExceptionWarning")
def test_a_learner_that_keeps_dying_is_left_stopped(tmp_path, monkeypatch):
    def broken_step(self):
        raise RuntimeError("a bug outside the update")

    monkeypatch.setattr(Learner, "step", broken_step)
    config = make_config(tmp_path, mode="thread", min_size=5, max_restarts=3, restart_window_s=60.0)
    config.checkpoint_every_s = 0
    warnings = []
    from tf_node.system import System
    from tf_node.testing.fakes import FakeAdapter
    system = System(config, FakeAdapter(), log=lambda line: None, warn=warnings.append)
    system.start()
    try:
        world = World(system)
        deadline = time.monotonic() + 20
        while not system.learners.given_up and time.monotonic() < deadline:
            world.run(5)
            time.sleep(0.02)
        assert system.status()["learners_given_up"] == [0]
        assert system.status()["learner_restarts"] == [2]  # died 3 times: restarted twice, then left
        assert any("left stopped" in line for line in warnings), warnings
        time.sleep(0.5)
        assert system.learners.restarts[0] == 2  # not restarted in a loop
        steps = system.actor_steps
        world.run(5)
        assert system.actor_steps == steps + 5  # the actors go on
    finally:
        system.shutdown()

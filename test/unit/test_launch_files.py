"""The package's launch files and how the studies read a launch's end (issue #28, items 10 and 12).

Item 10: tf_node.launch loaded the YAML into /tf_node but never cleared what an earlier launch had put there, so
an offline config's ``offline.exit_when_done`` stayed in force for the next, online, config on the same master:
that node trained offline again and exited. Every node of launch/*.launch with private parameters now has
``clear_params="true"``. Item 12: roslaunch exits 0 whatever its nodes did; the studies read tf_node's own exit
code from roslaunch's output (tf_node.studies.vdp.launcher.check_node_exit).
"""
import glob
import os
import shutil
import subprocess
import time
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest
import yaml

from tf_node.studies.vdp.launcher import (Launch, StageError, check_node_exit, node_exit_codes, package_path,
                                          write_node_config)

LAUNCH_FILES = sorted(glob.glob(package_path("launch", "*.launch")))
PRIVATE = ("param", "rosparam")


def _nodes(path):
    return ElementTree.parse(path).getroot().iter("node")


def test_every_node_with_private_parameters_clears_them():
    assert len(LAUNCH_FILES) > 10
    missing = []
    for path in LAUNCH_FILES:
        for node in _nodes(path):
            private = [child for child in node if child.tag in PRIVATE]
            if private and node.get("clear_params") != "true":
                missing.append(f"{os.path.basename(path)}: <node name={node.get('name')!r}>")
    assert not missing, "nodes whose private parameters an earlier launch may have left in force: " + ", ".join(missing)


# -- the behaviour: two launches on one master --------------------------------------------------------------------
needs_ros = pytest.mark.skipif(shutil.which("roslaunch") is None, reason="needs ROS (run through tools/run.sh)")


@pytest.fixture
def master(tmp_path):
    """A private master; this process's environment as it was afterwards (PrivateMaster points it there)."""
    from tf_node.ros.master import PrivateMaster

    saved = dict(os.environ)
    core = PrivateMaster(str(tmp_path / "master"))
    yield core
    core.close()
    os.environ.clear()
    os.environ.update(saved)


def _params(uri, name):
    import xmlrpc.client

    code, _, value = xmlrpc.client.ServerProxy(uri).getParam("/test", name)
    return value if code == 1 else None


def _services(uri):
    import xmlrpc.client

    code, _, (_, _, services) = xmlrpc.client.ServerProxy(uri).getSystemState("/test")
    return {name for name, _ in services}


def _configs(tmp_path):
    rng = np.random.default_rng(0)
    data = tmp_path / "linear.npz"
    inputs = rng.uniform(-1, 1, size=(200, 3)).astype(np.float32)
    np.savez(data, input_0=inputs, target=inputs)
    common = {"checkpoint_path": str(tmp_path / "node.pt"), "learners": {"mode": "serial"},
              "checkpoint_every_s": 0.0}
    offline = write_node_config(package_path("config", "demo_linear.yaml"), dict(common, offline={
        "enabled": True, "dataset": str(data), "max_updates": 20, "max_epochs": 0, "eval_every": 10,
        "exit_when_done": True}), str(tmp_path / "offline.yaml"))
    online = write_node_config(package_path("config", "demo_linear.yaml"), common, str(tmp_path / "online.yaml"))
    with open(online) as stream:
        assert "offline" not in yaml.safe_load(stream)
    return offline, online


@needs_ros
def test_a_launch_does_not_inherit_the_parameters_of_the_one_before(tmp_path, master):
    offline, online = _configs(tmp_path)
    first = Launch("tf_node.launch", {"config": offline, "required": True}, str(tmp_path / "offline.log"), master.env)
    deadline = time.monotonic() + 120
    while first.alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    first.stop()
    assert first.check_exit() == 0  # offline.exit_when_done: a clean end
    assert _params(master.uri, "/tf_node/offline/exit_when_done") is True  # what the master keeps after it

    second = Launch("tf_node.launch", {"config": online, "required": True}, str(tmp_path / "online.log"), master.env)
    try:
        deadline = time.monotonic() + 120
        while "/tf_node/get_status" not in _services(master.uri):
            assert second.alive(), f"the online node ended (it trained offline again?):\n{second.tail()}"
            assert time.monotonic() < deadline, second.tail()
            time.sleep(0.2)
        assert _params(master.uri, "/tf_node/offline") is None
        time.sleep(1.0)
        assert second.alive(), second.tail()
        assert "offline.exit_when_done" not in open(second.log_path).read()
    finally:
        second.stop()
    assert second.check_exit() == 0  # stopped by roslaunch's SIGINT, exit 0 (read from roslaunch's own log)


@needs_ros
def test_a_node_that_fails_is_seen_though_roslaunch_exits_0(tmp_path, master):
    bad = write_node_config(package_path("config", "demo_linear.yaml"), {"no_such_key": 1},
                            str(tmp_path / "bad.yaml"))
    launch = Launch("tf_node.launch", {"config": bad, "required": True}, str(tmp_path / "bad.log"), master.env)
    deadline = time.monotonic() + 120
    while launch.alive() and time.monotonic() < deadline:
        time.sleep(0.2)
    launch.stop()
    assert launch.process.returncode == 0  # roslaunch's own: nothing to see there
    with pytest.raises(StageError, match=r"tf_node did not end cleanly \(tf_node-\d+: exit code 2"):
        launch.check_exit()


@needs_ros
@pytest.mark.parametrize("old, new", [("rl_husky_goal_world", "rl_husky_world"), ("rl_ur10_reach_world", "rl_ur10_world")])
def test_the_old_rl_world_names_start_the_same_nodes(old, new):
    """Renamed after the robot, not one task (issue #28, item 17); the old name stays as a thin include."""
    def nodes(name):
        result = subprocess.run(["roslaunch", "--nodes", "tf_node", f"{name}.launch", "namespace:=world0"],
                                capture_output=True, text=True, timeout=60)
        assert result.returncode == 0, result.stderr
        return [line for line in result.stdout.splitlines() if line.startswith("/")]
    assert nodes(old) == nodes(new) == ["/world0/bullet_sim"]
    with open(package_path("launch", f"{old}.launch")) as stream:
        assert "Deprecated" in stream.read()


@needs_ros
@pytest.mark.parametrize("task, world", [("husky_goal", "rl_husky_world"), ("ur10_reach", "rl_ur10_world")])
def test_rl_launch_starts_the_robots_world(task, world):
    result = subprocess.run(["roslaunch", "--files", "tf_node", "rl.launch", f"task:={task}"], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f"{world}.launch" in {os.path.basename(path) for path in result.stdout.split()}


# -- reading roslaunch's output ------------------------------------------------------------------------------------
STARTED = "\x1b[1mprocess[world0/bullet_sim-1]: started with pid [11]\x1b[0m\nprocess[tf_node-3]: started with pid [13]\n"


def test_exit_codes_of_a_required_node():
    clean = STARTED + ("\x1b[31m================================================================================"
                       "REQUIRED process [tf_node-3] has died!\nprocess has finished cleanly\nlog file: /x/tf_node-3*.log"
                       "\nInitiating shutdown!\n====\x1b[0m\n")
    assert node_exit_codes(clean) == {"world0/bullet_sim-1": None, "tf_node-3": 0}
    aborted = STARTED + ("REQUIRED process [tf_node-3] has died!\nprocess has died [pid 13, exit code -6, cmd "
                         "/x/tf_node __name:=tf_node].\nlog file: /x\nInitiating shutdown!\n")
    assert node_exit_codes(aborted)["tf_node-3"] == -6
    with pytest.raises(StageError, match="tf_node-3: exit code -6"):
        check_node_exit(aborted, "", "tf_node", "here")
    assert check_node_exit(clean, "", "tf_node", "here") == 0


def test_exit_codes_of_nodes_roslaunch_stopped():
    log = ("[roslaunch][INFO] 2026-12-22 05:04:36,458: process[world0/bullet_sim-1]: SIGINT killed with return value 0\n"
           "[roslaunch][INFO] 2026-12-22 05:04:37,075: process[tf_node-3]: SIGTERM killed with return value -15\n")
    assert node_exit_codes(STARTED, log) == {"world0/bullet_sim-1": 0, "tf_node-3": -15}
    with pytest.raises(StageError, match="exit code -15"):
        check_node_exit(STARTED, log, "tf_node", "here")
    with pytest.raises(StageError, match="no exit code recorded"):  # roslaunch killed before it could say
        check_node_exit(STARTED, "", "tf_node", "here")
    died = STARTED + "[tf_node-3] process has died [pid 13, exit code 1, cmd x].\n"
    assert node_exit_codes(died)["tf_node-3"] == 1
    assert check_node_exit("process[tf_node_record-4]: started with pid [9]\n", "", "tf_node", "x") is None

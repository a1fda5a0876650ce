"""tools/run.sh, tools/env.sh and tools/env_loader.sh keep the caller's arguments away from catkin's setup
(issue #28, item 13): sourced with the caller's "$@" still set, catkin's setup.sh handed them to
_setup_util.py, so `tools/run.sh python3 -c ... --help` exited 127 ("usage:: command not found") without
running the command, and --extend or --local were taken by catkin as its own."""
import json
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ECHO = "import json, sys, tf_node.msg; print(json.dumps(sys.argv[1:]))"
ARGS = ["--help", "--extend", "--local", "a b", ""]


CLEAN_ENV = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp"), "LANG": "C.UTF-8"}
"""No catkin variables inherited from this test's own environment: the scripts must set them up."""


def _run(command, env=None):
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=60,
                          env=dict(CLEAN_ENV, **(env or {})))


def _argv(result):
    assert result.returncode == 0, f"exit {result.returncode}: {result.stdout}{result.stderr}"
    assert "command not found" not in result.stderr and "usage:" not in result.stderr, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def test_run_sh_hands_every_argument_to_the_command():
    assert _argv(_run([os.path.join(ROOT, "tools", "run.sh"), "python3", "-c", ECHO, *ARGS])) == ARGS


def test_env_sh_sourced_by_a_script_with_arguments_of_its_own():
    script = 'source tools/env.sh && python3 -c "$0" "$@"'
    assert _argv(_run(["bash", "-c", script, ECHO, *ARGS])) == ARGS


def test_env_loader_hands_the_node_command_its_arguments():
    # roslaunch <machine env-loader=...> runs `env_loader.sh <node command>`; a node given --help must get it.
    env = {"ROS_MASTER_URI": "http://127.0.0.1:11311", "ROS_IP": "127.0.0.1"}
    assert _argv(_run([os.path.join(ROOT, "tools", "env_loader.sh"), "python3", "-c", ECHO, *ARGS], env=env)) == ARGS


@pytest.mark.parametrize("flag", ["--extend"])
def test_catkin_options_do_not_change_the_environment(flag, tmp_path):
    # An earlier workspace in the environment (a .catkin marker makes it one): catkin's setup drops it, as
    # sourcing a workspace does, but took --extend from the caller as its own and kept it.
    old = tmp_path / "old_ws"
    old.mkdir()
    (old / ".catkin").write_text("")
    script = 'source tools/env.sh && echo "$CMAKE_PREFIX_PATH"'
    env = {"CMAKE_PREFIX_PATH": str(old)}
    plain = _run(["bash", "-c", script], env)
    flagged = _run(["bash", "-c", script, "_", flag], env)
    assert plain.returncode == flagged.returncode == 0
    assert flagged.stderr == plain.stderr == ""
    assert flagged.stdout == plain.stdout == os.path.join(ROOT, ".catkin_ws", "devel") + "\n"

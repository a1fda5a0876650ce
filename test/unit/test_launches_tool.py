"""The documented-launch check's reading of the docs (tf_node.testing.launches, make launches; issue #28, item 11).
The runs themselves are make launches' (about 2 minutes); these check which commands it finds and how."""
import os

from tf_node.testing import launches

DOC = '''# A page

Inline: `roslaunch tf_node a.launch x:=1
[y:=2]` and prose.

```bash
roslaunch tf_node b.launch [explore:=false] [mode:=realtime fast:=false] [gui:=true]   # a comment
export A=1                          roslaunch tf_node c.launch host:=h1 seed:=1
roscore & roslaunch tf_node d.launch
tools/run.sh roslaunch tf_node e.launch urdf:=/abs/robot.urdf \\
    spawn:="joint_state_controller arm_controller" world:=/abs/world.yaml
roslaunch tf_node f.launch config:=$(rospack find tf_node)/config/x.yaml   # loads data/x.pt
roslaunch tf_node tf_node.launch config:=my.yaml tf_files:="[a.py, b.py]"
```

```bash
roslaunch tf_node p.launch world_name:=lab
roslaunch tf_node q.launch world_name:=lab y:=-2
```
'''


def _commands(tmp_path, text=DOC):
    (tmp_path / "README.md").write_text(text)
    return launches.extract(str(tmp_path))


def test_commands_are_found_in_code_blocks_and_inline_code(tmp_path):
    found = {c.launch: c for c in _commands(tmp_path)}
    assert list(found) == ["b.launch", "c.launch", "d.launch", "e.launch", "f.launch", "tf_node.launch",
                           "p.launch", "q.launch", "a.launch"]
    assert found["a.launch"].args == ["x:=1"] and found["a.launch"].optional == [["y:=2"]]
    assert found["b.launch"].args == [] and found["b.launch"].optional == [
        ["explore:=false"], ["mode:=realtime", "fast:=false"], ["gui:=true"]]
    assert found["c.launch"].args == ["host:=h1", "seed:=1"]  # the second column of a side-by-side block
    assert found["e.launch"].args == ["urdf:=/abs/robot.urdf", "spawn:=joint_state_controller arm_controller",
                                      "world:=/abs/world.yaml"]  # a continued line, a quoted value
    assert found["f.launch"].args == ["config:=$(find tf_node)/config/x.yaml"]  # the comment is not an arg
    assert found["tf_node.launch"].args == ["config:=my.yaml", "tf_files:=[a.py, b.py]"]
    assert found["e.launch"].source == "README.md:10"


def test_runs_fill_in_placeholders_and_options(tmp_path):
    runs, skipped = launches.plan(_commands(tmp_path))
    by = {}
    for run in runs:
        by.setdefault("+".join(c.launch for c in run.commands), []).append(run)
    assert [r.args[0] for r in by["b.launch"]] == [[], ["explore:=false", "mode:=realtime", "fast:=false"]]
    assert any("gui:=true left out" in n for n in by["b.launch"][1].notes)
    assert [r.args for r in by["p.launch+q.launch"]] == [[["world_name:=lab"], ["world_name:=lab", "y:=-2"]]]
    assert not skipped
    notes = []
    assert launches.substitute("config:=my.yaml", "/clone", "/run", notes) == "config:=/clone/config/demo_linear.yaml"
    assert launches.substitute("urdf:=...", "/clone", "/run", notes) == "urdf:=franka_panda/panda.urdf"
    assert launches.substitute("spawn:=...", "/clone", "/run", notes) == "spawn:=joint_state_controller arm_controller"
    assert launches.substitute("config:=$(find tf_node)/config/x.yaml", "/clone", "/run", notes) == \
        "config:=/clone/config/x.yaml"
    assert launches.substitute("record_bag:=/abs/run1.bag", "/clone", "/run", notes) == "record_bag:=/run/run1.bag"
    assert launches.substitute("seed:=1", "/clone", "/run", notes) == "seed:=1"
    assert len(notes) == 4 and all(": " in n for n in notes)  # $(find tf_node) is no placeholder: no note


def test_every_command_of_the_real_docs_runs_or_is_skipped_with_a_reason():
    commands = launches.extract()
    runs, skipped = launches.plan(commands)
    assert len(commands) >= 25 and len(runs) >= 20
    ran = {c.launch for run in runs for c in run.commands}
    for command in commands:
        assert command.launch in ran or any(command is c for c, _ in skipped), command
    assert all(reason for _, reason in skipped)
    missing = sorted(launch for launch in ran if not os.path.isfile(os.path.join(launches.PACKAGE_DIR, "launch",
                                                                                   launch)))
    assert not missing, f"the docs name launch files that do not exist: {missing}"
    assert {"panda_world.launch", "iiwa_world.launch", "robot_world.launch", "vdp_online.launch",
            "remote_learner_host.launch", "rl.launch"} <= ran


def test_every_launch_file_is_run_or_said_why_not():
    """Item 10's "check each launch file still works": each of launch/ starts in make launches, or is a study's own,
    a deprecated name, or needs other hosts (each with its reason)."""
    runs, skipped = launches.plan(launches.extract())
    ran = {c.launch for run in runs for c in run.commands}
    accounted = ran | {c.launch for c, _ in skipped} | set(launches.NOT_RUN)
    files = {name for name in os.listdir(os.path.join(launches.PACKAGE_DIR, "launch")) if name.endswith(".launch")}
    assert files - accounted == set()
    assert "husky_laser_world.launch" in ran  # named in docs/worlds.md's table only
    assert not (set(launches.NOT_RUN) & ran), "NOT_RUN lists a launch file that runs after all"

"""Transfer-function files: loading, flawed records, reloading, bindings, namespaces and input checks.

TF files are written into pytest's tmp_path; the manager is wired to real actors through FakeAdapter.
"""
import math
import os
import textwrap

import pytest
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped
from std_msgs.msg import Float64

from tf_node.core.actor import Actor, RejectCounter
from tf_node.core.pairing import Pairer
from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
from tf_node.core.replay import ReplayMemory
from tf_node.models.mlp import MLP
from tf_node.testing.fakes import FakeAdapter
from tf_node.transfer import errors
from tf_node.transfer.loader import load_file
from tf_node.transfer.manager import TransferManager

HEADER = """\
import math
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped
from std_msgs.msg import Float64, String
from tf_node.transfer import action, latest, supervisor, world_state
"""
HEADER_LINES = HEADER.count("\n")

GOOD = HEADER + """
@world_state("state", Vector3Stamped)
def to_input(msg):
    v = msg.vector
    return torch.tensor([v.x, v.y, v.z])


@supervisor("target", Vector3Stamped)
def to_target(msg):
    v = msg.vector
    return torch.tensor([v.x, v.y, v.z])


@action("action", Vector3Stamped)
def to_action(output, msg, params):
    scale = params.get("scale", 1.0)
    reply = Vector3Stamped(vector=Vector3(*(scale * float(o) for o in output)))
    reply.header = msg.header
    return reply
"""


def write(tmp_path, name, body, bump=0):
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    if bump:  # make sure the watcher sees a new modification time
        stat = os.stat(path)
        os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + bump * 1_000_000_000))
    return str(path)


def line_of(path, text):
    with open(path) as stream:
        for number, line in enumerate(stream, 1):
            if text in line:
                return number
    raise AssertionError(f"{text!r} not in {path}")


def state(x, y=0.0, z=0.0, stamp=0.0):
    msg = Vector3Stamped(vector=Vector3(x, y, z))
    if stamp:
        msg.header.stamp.secs = int(stamp)
        msg.header.stamp.nsecs = int(round((stamp % 1) * 1e9))
    return msg


class Harness:
    """m actors over an identity-initialised linear model, wired to TF files through a FakeAdapter."""

    def __init__(self, files, namespaces=("",), params=None, input_shapes=((3,),), output_shape=(3,)):
        self.adapter = FakeAdapter()
        self.records = []
        torch.manual_seed(0)
        model = MLP([list(s) for s in input_shapes], list(output_shape), hidden=[])
        self.store = ParameterStore(model)
        self.replay = ReplayMemory(input_shapes, output_shape, capacity=100)
        self.rejects = RejectCounter()
        self.actors = [Actor(i, (lambda i=i: self.manager.functions(i)), ParameterClient(self.store, clone_model(model)),
                             self.replay, self.rejects, Pairer(slop=0.0, window=10.0))
                       for i in range(len(namespaces))]
        self.manager = TransferManager(files, self.adapter, list(namespaces), input_shapes, output_shape,
                                       params or {}, self.records.append)
        self.started = self.manager.start(self.actors)

    def deliver(self, topic, msg):
        return self.adapter.deliver(topic, msg)

    def published(self, topic="/action"):
        return self.adapter.published(topic)


# -- load_file ----------------------------------------------------------------------------------------------
def test_good_file_loads(tmp_path):
    path = write(tmp_path, "good.py", GOOD)
    functions, flawed = load_file(path)
    assert flawed == []
    by_name = {f.name: f for f in functions}
    assert sorted(by_name) == ["to_action", "to_input", "to_target"]
    assert by_name["to_input"].kind == "world_state" and by_name["to_input"].topic == "state"
    assert by_name["to_input"].msg_type is Vector3Stamped
    assert by_name["to_action"].wants_params and not by_name["to_input"].wants_params
    assert by_name["to_target"].line == line_of(path, "def to_target") - 1  # the decorator's line
    assert by_name["to_input"].label == "good.py:to_input"


def test_import_error_is_recorded_with_its_line(tmp_path):
    path = write(tmp_path, "raises.py", HEADER + """
def helper():
    return {}["missing"]

value = helper()
""")
    functions, flawed = load_file(path)
    assert functions == []
    (record,) = flawed
    assert record.kind == errors.IMPORT and record.file == path and record.function == ""
    assert record.line == line_of(path, 'return {}["missing"]')
    assert "KeyError" in record.message
    assert str(record).startswith(f"raises.py:{record.line}: import error")


def test_import_of_a_missing_module_is_an_import_record(tmp_path):
    path = write(tmp_path, "missing_module.py", HEADER + "import tf_node_no_such_module\n")
    (record,) = load_file(path)[1]
    assert record.kind == errors.IMPORT and record.line == line_of(path, "no_such_module")
    assert "tf_node_no_such_module" in record.message


def test_compile_error_has_line_and_offset(tmp_path):
    path = write(tmp_path, "broken.py", HEADER + """
@world_state("state", Vector3Stamped)
def to_input(msg):
    return torch.tensor([msg.vector.x,, 1.0])
""")
    functions, flawed = load_file(path)
    assert functions == []
    (record,) = flawed
    assert record.kind == errors.COMPILE
    assert record.line == line_of(path, "msg.vector.x,,")
    assert record.offset == len("    return torch.tensor([msg.vector.x,") + 1
    assert "SyntaxError" in record.message


def test_unreadable_file(tmp_path):
    (record,) = load_file(str(tmp_path / "nope.py"))[1]
    assert record.kind == errors.IMPORT and "cannot read file" in record.message


def test_file_without_a_decorator(tmp_path):
    path = write(tmp_path, "plain.py", HEADER + """
def to_input(msg):
    return torch.zeros(3)
""")
    functions, flawed = load_file(path)
    assert functions == []
    (record,) = flawed
    assert record.kind == errors.NO_DEFINITION and record.function == ""


def test_latest_without_a_kind_is_no_definition(tmp_path):
    path = write(tmp_path, "only_latest.py", HEADER + """
@latest("extra", "/extra", Float64)
def lonely(msg, extra):
    return None
""")
    (record,) = load_file(path)[1]
    assert record.kind == errors.NO_DEFINITION and record.function == "lonely"
    assert record.line == line_of(path, "@latest")


def test_two_kind_decorators_on_one_function(tmp_path):
    path = write(tmp_path, "stacked.py", HEADER + """
@world_state("state", Vector3Stamped)
@action("action", Vector3Stamped)
def both(msg):
    return torch.zeros(3)
""")
    functions, flawed = load_file(path)
    assert functions == []
    (record,) = flawed
    assert record.kind == errors.DUPLICATE and record.function == "both"
    assert "@action" in record.message and "@world_state" in record.message


def test_imported_functions_are_not_collected(tmp_path):
    write(tmp_path, "good.py", GOOD)
    other = write(tmp_path, "imports.py", HEADER + """
import sys
sys.path.insert(0, %r)
from good import to_input as borrowed

@action("action", Vector3Stamped)
def act(output, msg):
    return None
""" % str(tmp_path))
    functions, flawed = load_file(other)
    assert flawed == [] and [f.name for f in functions] == ["act"]


# -- TransferManager -------------------------------------------------------------------------------------------
def test_manager_wires_subscriptions_and_publishes_actions(tmp_path):
    harness = Harness([write(tmp_path, "good.py", GOOD)], params={"scale": 2.0})
    assert harness.started == [] and harness.records == []
    assert harness.adapter.subscribed_topics() == ["/state", "/target"]
    assert harness.manager.loaded() == ["good.py:to_action", "good.py:to_input", "good.py:to_target"]
    harness.deliver("/state", state(1.0, 2.0, 3.0, stamp=5.0))
    (reply,) = harness.published()
    # The model starts at whatever it is; the action is 2 x the model output (params injection).
    with torch.no_grad():
        expected = harness.actors[0].parameters.model(torch.tensor([[1.0, 2.0, 3.0]]))[0] * 2.0
    assert [reply.vector.x, reply.vector.y, reply.vector.z] == pytest.approx(expected.tolist(), rel=1e-5)
    assert reply.header.stamp.secs == 5
    assert len(harness.replay) == 0
    harness.deliver("/target", state(7.0, 8.0, 9.0, stamp=5.0))
    assert len(harness.replay) == 1
    inputs = harness.replay.state_dict()
    assert inputs["input_0"][0].tolist() == [1.0, 2.0, 3.0] and inputs["target"][0].tolist() == [7.0, 8.0, 9.0]


def test_duplicate_names_across_two_files(tmp_path):
    first = write(tmp_path, "first.py", GOOD)
    second = write(tmp_path, "second.py", HEADER + """
@world_state("other_state", Vector3Stamped)
def to_input(msg):
    return torch.zeros(3)
""")
    harness = Harness([first, second])
    duplicates = [r for r in harness.started if r.kind == errors.DUPLICATE]
    assert len(duplicates) == 1
    (record,) = duplicates
    assert record.file == second and record.function == "to_input" and "first.py" in record.message
    assert record.line == line_of(second, "@world_state")
    # The first file's functions run; the duplicate is not wired.
    assert "/other_state" not in harness.adapter.subscribed_topics()
    assert harness.manager.loaded() == ["first.py:to_action", "first.py:to_input", "first.py:to_target"]
    assert record in harness.manager.flawed_records() and record in harness.records


def test_two_world_state_functions_in_two_files_keep_no_wiring(tmp_path):
    first = write(tmp_path, "first.py", GOOD)
    second = write(tmp_path, "second.py", HEADER + """
@world_state("other_state", Vector3Stamped)
def other_input(msg):
    return torch.zeros(3)
""")
    harness = Harness([first, second])
    assert any(r.kind == errors.DUPLICATE and "more than one @world_state" in r.message for r in harness.started)


def test_runtime_error_recorded_sample_dropped_and_counted(tmp_path):
    path = write(tmp_path, "fragile.py", GOOD.replace(
        "    v = msg.vector\n    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
        "    v = msg.vector\n    scale = 1.0 / v.x\n    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor"))
    harness = Harness([path])
    harness.deliver("/state", state(0.0, 1.0, 1.0, stamp=1.0))
    assert harness.published() == []
    assert harness.rejects.counts() == {"transfer_function_error": 1}
    (record,) = [r for r in harness.records if r.kind == errors.RUNTIME]
    assert record.function == "to_input" and record.file == path
    assert record.line == line_of(path, "scale = 1.0 / v.x")
    assert "ZeroDivisionError" in record.message
    harness.deliver("/target", state(1.0, 1.0, 1.0, stamp=1.0))
    assert len(harness.replay) == 0  # the state never got to the pairer
    # The same function keeps running for good messages (no earlier version exists).
    harness.deliver("/state", state(2.0, 1.0, 1.0, stamp=2.0))
    assert len(harness.published()) == 1
    # Repeated failures are counted, not re-reported every time.
    for _ in range(5):
        harness.deliver("/state", state(0.0))
    assert harness.rejects.counts()["transfer_function_error"] == 6
    assert len([r for r in harness.records if r.kind == errors.RUNTIME]) == 1


def test_edit_then_reload_through_check_for_changes(tmp_path):
    path = write(tmp_path, "edit.py", GOOD)
    harness = Harness([path])
    assert harness.manager.check_for_changes() == []  # nothing changed
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    first = harness.published()[-1]
    write(tmp_path, "edit.py", GOOD.replace("scale = params.get(\"scale\", 1.0)", "scale = -10.0"), bump=1)
    assert harness.manager.check_for_changes() == []
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    second = harness.published()[-1]
    assert second.vector.x == pytest.approx(-10.0 * first.vector.x, rel=1e-5)
    assert second.vector.z == pytest.approx(-10.0 * first.vector.z, rel=1e-5)
    assert harness.manager.check_for_changes() == []  # the new mtime was remembered


def test_reload_that_adds_and_removes_functions_rewires(tmp_path):
    path = write(tmp_path, "edit.py", GOOD)
    harness = Harness([path])
    write(tmp_path, "edit.py", GOOD.replace('@supervisor("target"', '@supervisor("state"'), bump=1)
    assert harness.manager.check_for_changes() == []
    assert harness.adapter.subscribed_topics() == ["/state"]  # same-topic supervisor: no pairing topic
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert len(harness.replay) == 1


def test_broken_edit_keeps_the_old_functions_running(tmp_path):
    path = write(tmp_path, "edit.py", GOOD)
    harness = Harness([path])
    write(tmp_path, "edit.py", GOOD.replace("return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
                                           "return torch.tensor([v.x v.y])\n\n\n@supervisor"), bump=1)
    (record,) = harness.manager.check_for_changes()
    assert record.kind == errors.COMPILE and record.file == path
    assert record.line == line_of(path, "[v.x v.y]") and record.offset > 0
    assert record in harness.manager.flawed_records()
    harness.deliver("/state", state(1.0, 2.0, 3.0, stamp=1.0))
    harness.deliver("/target", state(1.0, 2.0, 3.0, stamp=1.0))
    assert len(harness.published()) == 1 and len(harness.replay) == 1
    assert harness.rejects.total == 0
    # Fixing the file clears the record.
    write(tmp_path, "edit.py", GOOD, bump=2)
    assert harness.manager.check_for_changes() == []
    assert harness.manager.flawed_records() == []


def test_new_version_that_raises_falls_back_to_the_previous_good_one(tmp_path):
    path = write(tmp_path, "edit.py", GOOD)
    harness = Harness([path])
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    good = harness.published()[-1]
    write(tmp_path, "edit.py", GOOD.replace("scale = params.get(\"scale\", 1.0)", "scale = params['no_such_key']"),
          bump=1)
    assert harness.manager.check_for_changes() == []  # it loads fine; it fails when it runs
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert len(harness.published()) == 1  # this step's action was dropped
    (record,) = [r for r in harness.records if r.kind == errors.RUNTIME]
    assert record.function == "to_action" and record.line == line_of(path, "no_such_key")
    assert "KeyError" in record.message and "previous version keeps running" in record.message
    assert harness.rejects.counts() == {"transfer_function_error": 1}
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert len(harness.published()) == 2
    assert harness.published()[-1].vector.x == pytest.approx(good.vector.x)


def test_latest_binding_passes_the_latest_message(tmp_path):
    path = write(tmp_path, "latest.py", HEADER + """
@world_state("state", Vector3Stamped)
@latest("extra", "/extra", Float64)
def to_input(msg, extra):
    return torch.tensor([msg.vector.x, msg.vector.y, -1.0 if extra is None else extra.data])
""")
    harness = Harness([path])
    assert harness.adapter.subscribed_topics() == ["/extra", "/state"]
    functions = harness.manager.functions(0)
    assert functions.to_input(state(1.0, 2.0))[0].tolist() == [1.0, 2.0, -1.0]
    harness.deliver("/extra", Float64(5.0))
    harness.deliver("/extra", Float64(6.0))
    assert functions.to_input(state(1.0, 2.0))[0].tolist() == [1.0, 2.0, 6.0]


def test_params_injection(tmp_path):
    path = write(tmp_path, "params.py", HEADER + """
@world_state("state", Vector3Stamped)
def to_input(msg, params):
    return torch.tensor([msg.vector.x * params["gain"], params["offset"], 0.0])
""")
    harness = Harness([path], params={"gain": 3.0, "offset": 0.5})
    assert harness.manager.functions(0).to_input(state(2.0))[0].tolist() == [6.0, 0.5, 0.0]


def test_relative_topics_resolve_per_actor_namespace(tmp_path):
    path = write(tmp_path, "ns.py", GOOD + """

@action("/shared", String)
def log(output, msg):
    return String(data="step")
""")
    harness = Harness([path], namespaces=["/robot_a", "robot_b"])
    assert harness.adapter.subscribed_topics() == ["/robot_a/state", "/robot_a/target",
                                                   "/robot_b/state", "/robot_b/target"]
    assert harness.deliver("/robot_a/state", state(1.0, 0.0, 0.0, stamp=1.0)) == 1
    assert len(harness.published("/robot_a/action")) == 1 and harness.published("/robot_b/action") == []
    harness.deliver("/robot_b/state", state(2.0, 0.0, 0.0, stamp=2.0))
    harness.deliver("/robot_b/state", state(3.0, 0.0, 0.0, stamp=3.0))
    assert len(harness.published("/robot_b/action")) == 2
    assert [a.timing.steps for a in harness.actors] == [1, 2]
    assert len(harness.published("/shared")) == 3  # an absolute topic is shared by the actors
    # Each actor pairs only with its own world's supervisor.
    harness.deliver("/robot_b/target", state(1.0, 0.0, 0.0, stamp=1.0))
    assert len(harness.replay) == 0
    harness.deliver("/robot_a/target", state(1.0, 0.0, 0.0, stamp=1.0))
    assert len(harness.replay) == 1


def test_wrong_message_type_rejected(tmp_path):
    harness = Harness([write(tmp_path, "good.py", GOOD)])
    harness.deliver("/state", Float64(1.0))
    assert harness.rejects.counts() == {"wrong_message_type": 1}
    assert harness.published() == []
    harness.deliver("/state", state(1.0))
    assert len(harness.published()) == 1


def test_action_of_the_wrong_message_type_rejected(tmp_path):
    path = write(tmp_path, "bad_action.py", GOOD.replace("    return reply\n", "    return String(data='x')\n"))
    harness = Harness([path])
    harness.deliver("/state", state(1.0))
    assert harness.rejects.counts() == {"wrong_message_type": 1} and harness.published() == []


@pytest.mark.parametrize("body, reason", [
    ("return torch.tensor([msg.vector.x, msg.vector.y])", "wrong_shape"),
    ("return torch.zeros(3, 1)", "wrong_shape"),
    ("return torch.zeros(3), torch.zeros(3)", "wrong_shape"),
    ("return torch.tensor([math.nan, 0.0, 0.0])", "not_finite"),
    ("return [math.inf, 0.0, 0.0]", "not_finite"),
    ("return torch.tensor([0.0, -math.inf, 0.0])", "not_finite"),
    ("return torch.tensor([0.0, 0.0, math.nan]).double()", "not_finite"),
    ("return 'not numbers'", "not_a_tensor"),
])
def test_bad_model_input_rejected(tmp_path, body, reason):
    path = write(tmp_path, "bad_input.py", GOOD.replace("return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
                                                        body + "\n\n\n@supervisor"))
    harness = Harness([path])
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert harness.rejects.counts() == {reason: 1}
    assert harness.published() == []


@pytest.mark.parametrize("body", [
    "return torch.tensor([3e38, 3e38, -3e38])",  # finite, though their sum is not
    "return torch.tensor([1.0, 2.0, 3.0], requires_grad=True) * 2",
    "return torch.tensor([1.0, 2.0, 3.0], dtype=torch.float64)",
    "return torch.zeros(6)[::2] + 1",
])
def test_finite_model_inputs_accepted(tmp_path, body):
    path = write(tmp_path, "good_input.py", GOOD.replace("return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
                                                         body + "\n\n\n@supervisor"))
    harness = Harness([path])
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert harness.rejects.counts() == {}
    assert len(harness.published()) == 1


def test_nan_in_the_message_rejected_and_list_inputs_accepted(tmp_path):
    path = write(tmp_path, "lists.py", GOOD.replace("return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
                                                    "return [v.x, v.y, v.z]\n\n\n@supervisor"))
    harness = Harness([path])
    harness.deliver("/state", state(math.nan, 0.0, 0.0))
    assert harness.rejects.counts() == {"not_finite": 1}
    harness.deliver("/state", state(1.0, 0.0, 0.0))
    assert len(harness.published()) == 1


def test_bad_target_rejected(tmp_path):
    path = write(tmp_path, "bad_target.py", GOOD.replace("return torch.tensor([v.x, v.y, v.z])\n\n\n@action",
                                                         "return torch.tensor([v.x, v.y])\n\n\n@action"))
    harness = Harness([path])
    harness.deliver("/state", state(1.0, stamp=1.0))
    harness.deliver("/target", state(1.0, stamp=1.0))
    assert harness.rejects.counts() == {"wrong_shape": 1} and len(harness.replay) == 0
    harness.deliver("/target", Float64(1.0))
    assert harness.rejects.counts() == {"wrong_shape": 1, "wrong_message_type": 1}


def test_world_state_returning_none_skips_the_step(tmp_path):
    path = write(tmp_path, "skip.py", GOOD.replace("    v = msg.vector\n    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor",
                                                   "    v = msg.vector\n    if v.x < 0:\n        return None\n"
                                                   "    return torch.tensor([v.x, v.y, v.z])\n\n\n@supervisor"))
    harness = Harness([path])
    harness.deliver("/state", state(-1.0))
    assert harness.published() == [] and harness.rejects.total == 0 and harness.actors[0].timing.steps == 0


def test_no_world_state_function_leaves_the_actors_idle(tmp_path):
    path = write(tmp_path, "actions_only.py", HEADER + """
@action("action", Vector3Stamped)
def act(output, msg):
    return None
""")
    harness = Harness([path])
    assert any(r.kind == errors.NO_DEFINITION and "no @world_state" in r.message for r in harness.started)
    assert harness.adapter.subscribed_topics() == []


def test_reload_rejects_a_file_of_another_node(tmp_path):
    harness = Harness([write(tmp_path, "good.py", GOOD)])
    with pytest.raises(ValueError, match="not a transfer-function file"):
        harness.manager.reload(str(tmp_path / "other.py"))


def test_shutdown_unsubscribes(tmp_path):
    harness = Harness([write(tmp_path, "good.py", GOOD)])
    harness.manager.shutdown()
    assert harness.adapter.subscribed_topics() == []
    assert harness.deliver("/state", state(1.0)) == 0


def test_falling_back_to_a_version_on_another_topic_wires_that_topic_again(tmp_path):
    path = write(tmp_path, "moved.py", GOOD)
    harness = Harness([path])
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert len(harness.published()) == 1
    # The edit moves the world state to another topic, and the new function raises when it runs.
    moved = GOOD.replace('@world_state("state"', '@world_state("moved_state"').replace(
        "    return torch.tensor([v.x, v.y, v.z])", "    raise RuntimeError('broken')")
    assert moved != GOOD and "moved_state" in moved and "broken" in moved
    write(tmp_path, "moved.py", moved, bump=1)
    assert harness.manager.check_for_changes() == []
    assert "/moved_state" in harness.adapter.subscribed_topics()
    harness.deliver("/moved_state", state(1.0, 2.0, 3.0))
    # The previous version runs again, on its own topic.
    assert "/state" in harness.adapter.subscribed_topics() and "/moved_state" not in harness.adapter.subscribed_topics()
    harness.deliver("/state", state(1.0, 2.0, 3.0))
    assert len(harness.published()) == 2


@pytest.mark.parametrize("shape", [(3,), (64,), (65,), (2, 3), (1, 4, 4)])
def test_finite_check_of_small_and_large_tensors(shape):
    # Up to 64 numbers in one dimension the check runs on Python floats, beyond on a dot product in numpy.
    from tf_node.core.actor import SampleRejected
    from tf_node.transfer.checks import check

    n = math.prod(shape)
    assert check(torch.full(shape, 3e38), shape, "f.py:f", "input 0").shape == shape
    for bad in (math.nan, math.inf, -math.inf):
        tensor = torch.zeros(n)
        tensor[n - 1] = bad
        with pytest.raises(SampleRejected) as error:
            check(tensor.view(shape), shape, "f.py:f", "input 0")
        assert error.value.reason == "not_finite" and "f.py:f input 0 holds NaN or inf" in str(error.value)
    with pytest.raises(SampleRejected, match="wrong_shape"):
        check(torch.zeros(n + 1), shape, "f.py:f", "input 0")

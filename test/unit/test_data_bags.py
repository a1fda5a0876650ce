"""Bags as data sets (tf_node.data.bags): small bags written with rosbag's writer, no master.

Each conversion is checked against the plain computation: the TF's formula applied to the messages the test
wrote, so the bag path (reader, deserialization, wiring, pairing, stacking) must reproduce it exactly.
"""
import os

import genpy
import numpy as np
import pytest
import rosbag
import torch
from geometry_msgs.msg import Vector3, Vector3Stamped
from nav_msgs.msg import Odometry
from std_msgs.msg import Float64

from tf_node.config import TRANSFER_DIR, ConfigError, load_config
from tf_node.data import bags
from tf_node.studies.vdp.oscillator import field
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter

VDP_TF = os.path.join(TRANSFER_DIR, "vdp_husky.py")
DEMO_TF = os.path.join(TRANSFER_DIR, "demo_linear.py")
READERS = ["rosbags", "rosbag"]


def odometry(x, y, stamp):
    msg = Odometry()
    msg.header.stamp = genpy.Time.from_sec(stamp)
    msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
    msg.pose.pose.orientation.w = 1.0
    return msg


def write_odometry_bag(path, positions, start=100.0, topic="/husky/odom"):
    with rosbag.Bag(str(path), "w") as bag:
        for i, (x, y) in enumerate(positions):
            msg = odometry(float(x), float(y), start + 0.02 * i)
            bag.write(topic, msg, t=msg.header.stamp)
    return str(path)


def vector(values, stamp=0.0):
    msg = Vector3Stamped(vector=Vector3(*(float(v) for v in values)))
    if stamp:
        msg.header.stamp = genpy.Time.from_sec(stamp)
    return msg


def vdp_conversion(files=(VDP_TF,), params=None):
    return bags.Conversion(list(files), ["husky"], [[2]], [2], dict(params or {"mu": 1.0}))


def positions(count, seed=0):
    return np.random.default_rng(seed).uniform(-2.5, 2.5, size=(count, 2))


@pytest.mark.parametrize("reader", READERS)
def test_odometry_bag_gives_the_vdp_samples_of_the_plain_computation(tmp_path, reader):
    points = positions(300)
    path = write_odometry_bag(tmp_path / "vdp.bag", points)
    arrays, report = bags.read_bags([path], vdp_conversion(), reader=reader)
    np.testing.assert_allclose(arrays["input_0"], points.astype(np.float32))
    np.testing.assert_allclose(arrays["target"], field(points).astype(np.float32), rtol=1e-6, atol=1e-6)
    assert report.samples == report.messages == 300 and report.reader == reader
    assert not report.rejected and not report.unpaired


def test_both_readers_give_identical_arrays(tmp_path):
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(100, seed=1))
    first, _ = bags.read_bags([path], vdp_conversion(), reader="rosbags")
    second, _ = bags.read_bags([path], vdp_conversion(), reader="rosbag")
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])


def test_a_list_and_a_folder_of_bags_are_read_in_record_order(tmp_path):
    # two recordings that interleave in time: the samples come out in record order, not bag by bag
    points = positions(40, seed=2)
    folder = tmp_path / "bags"
    folder.mkdir()
    with rosbag.Bag(str(folder / "a.bag"), "w") as a, rosbag.Bag(str(folder / "b.bag"), "w") as b:
        for i, (x, y) in enumerate(points):
            msg = odometry(float(x), float(y), 10.0 + i)
            (a if i % 2 else b).write("/husky/odom", msg, t=msg.header.stamp)
    for spec in (str(folder), [str(folder / "a.bag"), str(folder / "b.bag")]):
        arrays, report = bags.load_bags(spec, vdp_conversion(), cache=False)
        assert len(report.bags) == 2
        np.testing.assert_allclose(arrays["input_0"], points.astype(np.float32))


def test_state_and_target_on_two_topics_pair_by_header_stamp_in_either_order(tmp_path):
    matrix = np.array([[0.5, -0.3, 0.2], [0.1, 0.8, -0.4], [-0.6, 0.2, 0.3]])
    states = np.random.default_rng(3).uniform(-1, 1, size=(50, 3))
    path = str(tmp_path / "demo.bag")
    with rosbag.Bag(path, "w") as bag:
        for i, state in enumerate(states):
            stamp = 1.0 + 0.1 * i
            first, second = ("/demo/state", state), ("/demo/target", matrix @ state)
            if i % 2:  # the supervisor's message recorded before its state's: pairs all the same
                first, second = second, first
            for offset, (topic, values) in enumerate((first, second)):
                bag.write(topic, vector(values, stamp), t=genpy.Time.from_sec(stamp + 0.001 * offset))
        bag.write("/demo/state", vector([9, 9, 9], 99.0), t=genpy.Time.from_sec(99.0))  # no target: unpaired
    conversion = bags.Conversion([DEMO_TF], [""], [[3]], [3], {"action_scale": 1.0})
    arrays, report = bags.read_bags([path], conversion)
    order = np.argsort(arrays["input_0"][:, 0])  # pairs complete in record order: compare as sets of rows
    expected = np.argsort(states[:, 0].astype(np.float32))
    np.testing.assert_allclose(arrays["input_0"][order], states[expected].astype(np.float32))
    np.testing.assert_allclose(arrays["target"][order], (states[expected] @ matrix.T).astype(np.float32),
                               rtol=1e-6, atol=1e-6)
    assert report.samples == 50 and report.unpaired == 1


def test_unstamped_messages_pair_by_arrival_within_the_window_of_record_time(tmp_path):
    path = str(tmp_path / "unstamped.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/demo/state", vector([1, 2, 3]), t=genpy.Time.from_sec(10.0))
        bag.write("/demo/target", vector([4, 5, 6]), t=genpy.Time.from_sec(10.5))   # within 1 s: a pair
        bag.write("/demo/state", vector([7, 8, 9]), t=genpy.Time.from_sec(20.0))
        bag.write("/demo/target", vector([0, 0, 0]), t=genpy.Time.from_sec(23.0))   # 3 s later: none
    conversion = bags.Conversion([DEMO_TF], [""], [[3]], [3], {}, pairing_window_s=1.0)
    arrays, report = bags.read_bags([path], conversion)
    np.testing.assert_array_equal(arrays["input_0"], [[1, 2, 3]])
    np.testing.assert_array_equal(arrays["target"], [[4, 5, 6]])
    assert report.unpaired == 2


def test_latest_binding_reads_the_latest_message_before_the_state_in_record_order(tmp_path):
    tf = tmp_path / "latest_tf.py"
    tf.write_text(
        "import torch\n"
        "from geometry_msgs.msg import Vector3Stamped\n"
        "from std_msgs.msg import Float64\n"
        "from tf_node.transfer import latest, supervisor, world_state\n"
        "@world_state('state', Vector3Stamped)\n"
        "@latest('gain', 'gain', Float64)\n"
        "def state(msg, gain):\n"
        "    if gain is None:\n"
        "        return None\n"
        "    return torch.tensor([msg.vector.x * gain.data])\n"
        "@supervisor('state', Vector3Stamped)\n"
        "def target(msg):\n"
        "    return torch.tensor([msg.vector.y])\n")
    path = str(tmp_path / "latest.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/state", vector([1, 10, 0]), t=genpy.Time.from_sec(1.0))    # no gain yet: skipped
        bag.write("/gain", Float64(2.0), t=genpy.Time.from_sec(1.5))
        bag.write("/state", vector([1, 20, 0]), t=genpy.Time.from_sec(2.0))
        bag.write("/gain", Float64(3.0), t=genpy.Time.from_sec(2.5))
        bag.write("/state", vector([1, 30, 0]), t=genpy.Time.from_sec(3.0))
    arrays, report = bags.read_bags([path], bags.Conversion([str(tf)], [""], [[1]], [1], {}))
    np.testing.assert_array_equal(arrays["input_0"], [[2.0], [3.0]])
    np.testing.assert_array_equal(arrays["target"], [[20.0], [30.0]])
    assert report.skipped == 1


def _failing_vdp_tf(tmp_path, body="    if p.x < 0:\n        raise RuntimeError('left half')\n"):
    tf = tmp_path / "flaky_vdp.py"
    tf.write_text(
        "import math\nimport torch\n"
        "from nav_msgs.msg import Odometry\n"
        "from tf_node.transfer import supervisor, world_state\n"
        "@world_state('odom', Odometry)\n"
        "def position(msg):\n"
        "    p = msg.pose.pose.position\n"
        + body +
        "    return torch.tensor([p.x, p.y])\n"
        "@supervisor('odom', Odometry)\n"
        "def target(msg):\n"
        "    p = msg.pose.pose.position\n"
        "    return torch.tensor([p.y, math.nan if p.y > 2.0 else p.x])\n")
    return str(tf)


def test_a_tf_failing_on_some_messages_drops_those_counted_by_reason_and_keeps_the_rest(tmp_path):
    points = positions(400, seed=4)
    path = write_odometry_bag(tmp_path / "vdp.bag", points)
    arrays, report = bags.read_bags([path], vdp_conversion([_failing_vdp_tf(tmp_path)]))
    raises = points[:, 0] < 0
    not_finite = ~raises & (points[:, 1] > 2.0)
    keep = ~raises & ~not_finite
    assert report.rejected == {"transfer_function_error": int(raises.sum()), "not_finite": int(not_finite.sum())}
    np.testing.assert_allclose(arrays["input_0"], points[keep].astype(np.float32))
    assert report.samples == keep.sum() and "flaky_vdp.py:9 position()" in report.errors[0]


def test_a_bag_with_no_usable_sample_is_an_error_naming_the_reasons(tmp_path):
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(20))
    tf = _failing_vdp_tf(tmp_path, body="    raise ValueError('always')\n")
    with pytest.raises(bags.DatasetError, match=r"no usable sample.*transfer_function_error: 20.*always"):
        bags.read_bags([path], vdp_conversion([tf]))


def test_a_bag_without_the_world_state_topic_names_the_topic_and_what_the_bag_holds(tmp_path):
    path = write_odometry_bag(tmp_path / "other.bag", positions(5), topic="/robot/odom")
    with pytest.raises(bags.DatasetError, match=r"/husky/odom.*the bags hold /robot/odom"):
        bags.read_bags([path], vdp_conversion())
    # bags.remap reads the recording under the name the TFs use
    conversion = vdp_conversion()
    conversion.remap = {"/robot/odom": "/husky/odom"}
    assert bags.read_bags([path], conversion)[1].samples == 5


def test_a_topic_of_another_type_is_an_error_naming_both_types(tmp_path):
    path = str(tmp_path / "wrong.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write("/husky/odom", Float64(1.0), t=genpy.Time.from_sec(1.0))
    with pytest.raises(bags.DatasetError, match=r"/husky/odom holds std_msgs/Float64.*nav_msgs/Odometry"):
        bags.read_bags([path], vdp_conversion())


def test_missing_bags_and_empty_folders_are_named(tmp_path):
    with pytest.raises(bags.DatasetError, match="bag not found: .*missing.bag"):
        bags.expand(str(tmp_path / "missing.bag"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(bags.DatasetError, match="holds no .bag file"):
        bags.expand(str(tmp_path / "empty"))
    with pytest.raises(bags.DatasetError, match="not a .bag file"):
        bags.expand([str(tmp_path / "train.npz")])


def test_cache_hit_on_a_second_run_and_a_rebuild_after_an_edit(tmp_path):
    points = positions(200, seed=5)
    path = write_odometry_bag(tmp_path / "vdp.bag", points)
    tf = tmp_path / "vdp_copy.py"
    tf.write_text(open(VDP_TF).read())
    cache = str(tmp_path / "cache")

    def load(params=None):
        return bags.load_bags(path, vdp_conversion([str(tf)], params), cache_dir=cache)

    first, report = load()
    assert not report.cached and len(os.listdir(cache)) == 1
    second, report = load()
    assert report.cached and report.samples == 200
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])
    assert not load({"mu": 2.0})[1].cached                  # other params: another key
    tf.write_text(open(VDP_TF).read().replace('params.get("mu", 1.0)', 'params.get("mu", 1.0) * 0.5'))
    edited, report = load()
    assert not report.cached                                # an edited TF converts again
    np.testing.assert_allclose(edited["target"][:, 1], 2 * first["target"][:, 1], rtol=1e-6)
    stat = os.stat(path)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))
    assert not load()[1].cached                             # a re-recorded bag: converts again


def test_an_edited_helper_module_of_a_tf_converts_again(tmp_path, monkeypatch):
    # The key follows what the TF file imports of its own (a task or a study's maths, here a module beside it),
    # through that module's own imports, but not installed libraries.
    helpers = tmp_path / "helpers"
    helpers.mkdir()
    (helpers / "vdp_gain.py").write_text("from vdp_scale import SCALE\nGAIN = SCALE\n")
    (helpers / "vdp_scale.py").write_text("SCALE = 1.0\n")
    monkeypatch.syspath_prepend(str(helpers))
    tf = tmp_path / "vdp_helper.py"
    tf.write_text(open(VDP_TF).read() + "\nfrom vdp_gain import GAIN  # noqa\n")
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(50, seed=2))
    cache = str(tmp_path / "cache")

    def load():
        return bags.load_bags(path, vdp_conversion([str(tf)]), cache_dir=cache)[1]

    assert not load().cached and load().cached
    (helpers / "vdp_scale.py").write_text("SCALE = 2.0\n")  # two imports away from the TF file
    assert not load().cached
    followed = bags.helper_files([str(tf)])
    assert {os.path.basename(f) for f in followed} >= {"vdp_gain.py", "vdp_scale.py", "oscillator.py"}
    assert not any("site-packages" in f or f.startswith("/usr/lib/python3") for f in followed)  # numpy, torch


def test_a_damaged_cache_entry_is_converted_again(tmp_path):
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(10))
    cache = str(tmp_path / "cache")
    bags.load_bags(path, vdp_conversion(), cache_dir=cache)
    entry = os.path.join(cache, os.listdir(cache)[0])
    with open(os.path.join(entry, "target.npy"), "wb") as stream:
        stream.write(b"not an npy")
    arrays, report = bags.load_bags(path, vdp_conversion(), cache_dir=cache)
    assert not report.cached and len(arrays["target"]) == 10


# -- damaged bags ------------------------------------------------------------------------------------------------
def damage_in_the_middle(path, size=4096):
    """Zero ``size`` bytes in the middle of a bag's data (issue #28 item 14): its index, at the end, stays intact."""
    length = os.path.getsize(path)
    with open(path, "r+b") as stream:
        stream.seek(length // 2)
        stream.write(b"\0" * size)
    return length // 2


def write_big_odometry_bag(path, count=3000, start=100.0, compression="none", seed=0):
    with rosbag.Bag(str(path), "w", compression=compression) as bag:
        for i, (x, y) in enumerate(positions(count, seed)):
            msg = odometry(float(x), float(y), start + 0.02 * i)
            bag.write("/husky/odom", msg, t=msg.header.stamp)
    return str(path)


@pytest.mark.parametrize("compression", ["none", "bz2"])
@pytest.mark.parametrize("reader", READERS)
def test_a_bag_damaged_inside_its_data_is_an_error_naming_the_bag_and_the_place(tmp_path, reader, compression):
    # Issue #28 item 14: rosbags raised "ReaderError: Could not read uint8 field 'op'" and Debian's rosbag
    # "ROSBagFormatException" out of the node, naming neither the bag nor where.
    path = write_big_odometry_bag(tmp_path / "damaged.bag", compression=compression)
    zeroed = damage_in_the_middle(path)
    bags.reader_class(reader)(path).close()  # the index is intact: it opens
    with pytest.raises(bags.DatasetError) as caught:
        bags.read_bags([path], vdp_conversion(), reader=reader)
    text = str(caught.value)
    assert text.startswith(f"{path}: damaged bag, reading stopped at message ")
    number = int(text.split("reading stopped at message ")[1].split(" ")[0].replace(",", ""))
    assert 1 <= number <= 3000 and "of 3,000 on the transfer functions' topics" in text
    if compression == "none":  # the record that failed lies in the zeroed bytes (or just after them)
        byte = int(text.split("record at byte ")[1].split(")")[0].replace(",", ""))
        assert zeroed - 1000 <= byte <= zeroed + 4096 and 1000 < number < 2000
        assert ("ReaderError" if reader == "rosbags" else "ROSBagFormatException") in text  # the reader's words
    else:  # the chunk does not decompress: its first message is where reading stops
        assert "compressed chunk at byte " in text and "OSError: Invalid data stream" in text
    # the node's path (load_bags, with the cache): the same error with the key, every run, nothing cached
    cache = str(tmp_path / "cache")
    for _ in range(2):
        with pytest.raises(bags.DatasetError, match=rf"^offline.dataset: {path}: damaged bag, reading stopped"):
            bags.load_bags(path, vdp_conversion(), reader=reader, cache_dir=cache, key="offline.dataset")
    assert not os.path.isdir(cache) or os.listdir(cache) == []


@pytest.mark.parametrize("reader", READERS)
def test_a_folder_skips_and_counts_a_damaged_bag_and_reads_the_rest_as_if_it_were_not_there(tmp_path, reader):
    folder = tmp_path / "bags"
    folder.mkdir()
    damaged = write_big_odometry_bag(folder / "a.bag")
    damage_in_the_middle(damaged)
    # the good bag's messages interleave with the damaged one's first messages, which went through the TFs before
    # the damage was met: they must not be in the samples
    good = write_big_odometry_bag(folder / "b.bag", count=500, start=100.01, seed=1)
    alone, _ = bags.read_bags([good], vdp_conversion(), reader=reader)
    cache = str(tmp_path / "cache")
    for run in range(2):  # a conversion, then the cache: both say what was skipped
        arrays, report = bags.load_bags(str(folder), vdp_conversion(), reader=reader, cache_dir=cache)
        assert report.cached == (run == 1)
        for key in alone:
            np.testing.assert_array_equal(arrays[key], alone[key])
        assert report.bags == [good] and list(report.damaged) == [damaged]
        summary = report.summary()
        assert "; 1 damaged bag skipped: " in summary
        assert f"{damaged}: damaged bag, reading stopped at message" in summary
        assert report.samples == 500
    # the same bags named by themselves: the damaged one is an error, cache entry or not
    for cache_dir in (cache, str(tmp_path / "other_cache")):
        with pytest.raises(bags.DatasetError, match=rf"^dataset: {damaged}: damaged bag"):
            bags.load_bags([damaged, good], vdp_conversion(), reader=reader, cache_dir=cache_dir)
    # a folder of damaged bags only: an error naming them
    (folder / "b.bag").unlink()
    with pytest.raises(bags.DatasetError, match=rf"every bag is damaged, none to read: {damaged}: damaged bag"):
        bags.load_bags(str(folder), vdp_conversion(), reader=reader, cache=False)


def test_a_folder_skips_a_bag_that_does_not_open_and_a_damaged_bag_stops_the_offline_stage(tmp_path):
    folder = tmp_path / "bags"
    folder.mkdir()
    good = write_odometry_bag(folder / "b.bag", positions(300, seed=4))
    (folder / "a.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\0" * 100)  # a header and nothing else
    system = System(node_config(tmp_path, str(folder), max_updates=20), FakeAdapter(), log=lambda line: None)
    assert system.run_offline().updates == 20
    report = system.bag_reports["offline.dataset"]
    assert report.bags == [good] and report.samples == 300
    assert list(report.damaged) == [str(folder / "a.bag")] and "not a readable bag" in report.summary()
    damaged = write_big_odometry_bag(tmp_path / "damaged.bag")
    damage_in_the_middle(damaged)
    system = System(node_config(tmp_path, damaged, max_updates=20), FakeAdapter(), log=lambda line: None)
    with pytest.raises(bags.DatasetError, match=rf"offline.dataset: {damaged}: damaged bag, reading stopped at "
                                                r"message [\d,]+ of 3,000"):
        system.run_offline()  # a ValueError: the node's offline stage logs it and exits 2, no traceback


# -- the node's offline stage from a bag ----------------------------------------------------------------------
def node_config(tmp_path, dataset, **offline):
    values = {
        "seed": 0,
        "model": {"input_shapes": [[2]], "output_shape": [2], "hidden": [32, 32]},
        "learners": {"count": 1, "mode": "serial", "batch_size": 16, "learning_rate": 3e-3},
        "actors": {"namespaces": ["husky"]},
        "transfer": {"files": ["vdp_husky.py"], "watch": False, "params": {"mu": 1.0}},
        "offline": dict({"enabled": True, "dataset": dataset, "max_epochs": 0, "max_updates": 600,
                         "eval_every": 100, "test_fraction": 0.2}, **offline),
        "bags": {"cache_dir": str(tmp_path / "cache"), "progress": False},
        "checkpoint_path": str(tmp_path / "offline.pt"),
    }
    return load_config(values)


def test_offline_stage_trains_from_a_bag_and_its_checkpoint_loads_into_a_running_node(tmp_path):
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(1000, seed=6))
    config = node_config(tmp_path, path, exit_when_done=True)
    system = System(config, FakeAdapter(), log=lambda line: None)
    report = system.run_offline()
    assert report.updates == 600 and report.final_test_loss < report.history[0][-1] / 3
    assert system.bag_reports["offline.dataset"].samples == 1000
    saved = system.save_offline()
    fresh = System(node_config(tmp_path, path, enabled=False), FakeAdapter(), log=lambda line: None)
    fresh.start()
    try:
        assert fresh.load(saved) == 600
        for ours, theirs in zip(system.model.state_dict().values(), fresh.model.state_dict().values()):
            assert torch.equal(ours, theirs)
    finally:
        fresh.shutdown()


def test_bag_and_npz_of_the_same_samples_train_the_same_network(tmp_path):
    points = positions(500, seed=7)
    path = write_odometry_bag(tmp_path / "vdp.bag", points)
    npz = str(tmp_path / "vdp.npz")
    np.savez(npz, input_0=points.astype(np.float32), target=field(points).astype(np.float32))
    models = []
    for dataset in (path, npz):
        system = System(node_config(tmp_path, dataset, max_updates=200), FakeAdapter(), log=lambda line: None)
        system.run_offline()
        models.append(system.model.state_dict())
    for key in models[0]:
        torch.testing.assert_close(models[0][key], models[1][key], rtol=1e-5, atol=1e-6)


def test_config_takes_bags_in_every_data_set_key_and_names_a_missing_one(tmp_path):
    path = write_odometry_bag(tmp_path / "vdp.bag", positions(10))
    config = node_config(tmp_path, [path, path], test_dataset=path)
    assert config.offline.dataset == [path, path]
    with pytest.raises(ConfigError, match=r"offline.dataset: bag not found: .*nope.bag"):
        node_config(tmp_path, str(tmp_path / "nope.bag"))
    with pytest.raises(ConfigError, match=r"evaluation.dataset: folder .* holds no .bag"):
        values = {"transfer": {"files": ["vdp_husky.py"]}, "evaluation": {"dataset": str(tmp_path)}}
        (tmp_path / "vdp.bag").unlink()
        load_config(values)
    with pytest.raises(ConfigError, match="offline.exit_when_done: needs offline.enabled"):
        load_config({"offline": {"exit_when_done": True}})


def test_batch_done_after_exit_after_updates(tmp_path):
    values = {
        "seed": 0, "model": {"input_shapes": [[3]], "output_shape": [3], "hidden": [8]},
        "learners": {"mode": "serial", "batch_size": 4, "exit_after_updates": 5},
        "replay": {"capacity": 100, "min_size": 4},
        "transfer": {"files": ["demo_linear.py"], "watch": False},
    }
    system = System(load_config(values), FakeAdapter(), log=lambda line: None)
    system.start()
    try:
        steps = 0
        while system.batch_done() is None:
            steps += 1
            assert steps < 50, "exit_after_updates never reached"
            system.adapter.deliver("/demo/state", vector([0.1 * steps, 0, 0], steps))
            system.adapter.deliver("/demo/target", vector([0, 0.1 * steps, 0], steps))
        assert "5 updates" in system.batch_done()
        # the serial learner steps after each actor step; step k's pair is stored when its target comes, after
        # that step: min_size 4 is there from step 5 on, one update per step, so 5 updates at step 9
        assert steps == 9
    finally:
        system.shutdown()


def test_typed_config_union_takes_a_string_or_a_list_and_names_the_key_otherwise():
    from tf_node.typed_config import from_mapping
    from tf_node.config import OfflineConfig
    assert from_mapping(OfflineConfig, {"dataset": "a.npz"}).dataset == "a.npz"
    assert from_mapping(OfflineConfig, {"dataset": ["a.bag", "b.bag"]}).dataset == ["a.bag", "b.bag"]
    with pytest.raises(ConfigError, match=r"offline.dataset: expected a list, got 3"):
        from_mapping(OfflineConfig, {"dataset": 3}, "offline.")

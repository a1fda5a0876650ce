"""What ``record:=true`` records: the topics a loaded TF set reads and writes, and tf_node's stats (no master)."""
import pytest

from tf_node.config import TRANSFER_DIR
from tf_node.ros.record import rosbag_command, topics_to_record
from tf_node.testing.fakes import FakeAdapter
from tf_node.transfer.manager import TransferManager


class Hooks:
    def on_world_state(self, msg):
        pass

    def on_supervisor(self, msg):
        pass


def test_the_vdp_tfs_read_odom_and_write_cmd_vel_in_the_actor_namespace():
    manager = TransferManager([f"{TRANSFER_DIR}/vdp_husky.py"], FakeAdapter(), ["husky"], [[2]], [2])
    assert manager.start([Hooks()]) == []
    assert manager.topics() == (["/husky/odom"], ["/husky/cmd_vel"])


def test_latest_bindings_and_several_actors_are_all_recorded():
    manager = TransferManager([f"{TRANSFER_DIR}/ur10_reach.py"], FakeAdapter(), ["arm0", "arm1"],
                              [[3, 64, 64], [6]], [6])
    assert manager.start([Hooks(), Hooks()]) == []
    read, written = manager.topics()
    assert read == sorted(f"/{arm}/{topic}" for arm in ("arm0", "arm1")
                          for topic in ("camera/image_raw", "camera/depth/image_raw", "joint_states"))
    assert written == ["/arm0/arm_controller/command", "/arm1/arm_controller/command"]


def test_topics_to_record_is_the_union_without_duplicates():
    io = {"read": ["/husky/odom"], "written": ["/husky/cmd_vel"], "stats": ["/tf_node/status", "/husky/odom"]}
    assert topics_to_record(io) == ["/husky/cmd_vel", "/husky/odom", "/tf_node/status"]
    with pytest.raises(ValueError, match="lacks stats"):
        topics_to_record({"read": [], "written": []})


def test_rosbag_command_passes_roslaunch_names_on():
    command = rosbag_command("/tmp/run.bag", ["/a", "/b"], ["__name:=tf_node_record", "__log:=/tmp/x.log"])
    assert command == ["rosbag", "record", "-O", "/tmp/run.bag", "/a", "/b", "__name:=tf_node_record",
                       "__log:=/tmp/x.log"]
    with pytest.raises(ValueError):
        rosbag_command("/tmp/run.bag", [], [])

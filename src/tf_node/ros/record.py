"""``tf_node_record``: ``rosbag record`` of what one tf_node's transfer functions read and write, plus its stats.

    roslaunch tf_node tf_node.launch config:=... record:=true record_bag:=/abs/run.bag

The topics live in the TF files, not in the launch file, so this node asks the running tf_node: it waits for
the node's ``~get_status`` service (advertised once the TFs are loaded and wired), reads the node's
``~io_topics`` parameter (set just before that service) and then *becomes* ``rosbag record`` (exec), with the
ROS name roslaunch gave it: roslaunch's SIGINT at shutdown then reaches rosbag itself, which closes the bag
(``NAME.bag.active`` -> ``NAME.bag``). ``/clock`` is not recorded: ``rosbag play --clock`` makes its own from
the record times. TF topics added by a later reload are not recorded (the list is taken once, at start).
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Dict, List, Sequence

SERVICE_WAIT_S = 600.0
"""How long to wait for tf_node: its offline stage runs before its services appear."""


def topics_to_record(io_topics: Dict[str, Sequence[str]]) -> List[str]:
    """The union of what the TFs read and write and the node's stats topics, sorted, without duplicates."""
    keys = ("read", "written", "stats")
    missing = [key for key in keys if key not in io_topics]
    if missing:
        raise ValueError(f"~io_topics lacks {', '.join(missing)}: {io_topics!r}")
    return sorted({topic for key in keys for topic in io_topics[key]})


def rosbag_command(output: str, topics: Sequence[str], ros_args: Sequence[str], extra: Sequence[str] = ()) -> List[str]:
    """``rosbag record -O output topics...`` with roslaunch's ``__name``/``__log`` arguments passed on."""
    if not topics:
        raise ValueError("no topic to record")
    return ["rosbag", "record", "-O", output, *extra, *topics, *ros_args]


def main(argv=None) -> None:
    import rosgraph
    import rospy
    from rosgraph.names import ns_join

    argv = list(sys.argv if argv is None else argv)
    ros_args = [a for a in argv[1:] if ":=" in a]
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--node", default="tf_node", help="the tf_node to record (relative: in our namespace)")
    parser.add_argument("--output", required=True, help="the bag (rosbag record -O; relative: to ROS_HOME)")
    parser.add_argument("--wait", type=float, default=SERVICE_WAIT_S, help="seconds to wait for the node")
    args = parser.parse_args(rospy.myargv(argv)[1:])
    node = args.node if args.node.startswith("/") else ns_join(rosgraph.names.get_ros_namespace(), args.node)
    master = rosgraph.Master("/tf_node_record")
    service = ns_join(node, "get_status")
    deadline = time.monotonic() + args.wait
    while True:  # the master API directly: a node of our own would compete for the name rosbag takes
        try:
            master.lookupService(service)
            break
        except (rosgraph.MasterException, OSError):
            if time.monotonic() > deadline:
                sys.exit(f"tf_node_record: {service} did not appear within {args.wait:.0f} s")
            time.sleep(0.1)
    topics = topics_to_record(master.getParam(ns_join(node, "io_topics")))
    output = os.path.expanduser(args.output)
    if os.path.dirname(output):
        os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
    command = rosbag_command(output, topics, ros_args)
    print(f"tf_node_record: {' '.join(command[:4])} {len(topics)} topics: {' '.join(topics)}", flush=True)
    os.execvp(command[0], command)

"""``scripts/spawn_model``: put a model into a running bullet world, with gazebo_ros spawn_model's arguments.

    rosrun tf_node spawn_model -param box_description -model box -x 1 -y 0 -z 0.5
    rosrun tf_node spawn_model -file /abs/box.urdf -model box2 -gazebo_namespace /world1

``-param`` reads the URDF text from a parameter (as ``spawn_model -param robot_description``), ``-file`` from a
file; ``-urdf`` is accepted and ignored (URDF is the only model format here; SDF models go in the world file).
The service is ``<gazebo_namespace>/spawn_model``, by default in this node's namespace, where robot_world.launch
puts the world's services (``/<world_name>`` when the world is shared). A model goes in as a passive body: a
robot with controllers joins through robot_world.launch instead.
"""
from __future__ import annotations

import argparse
import sys

import pybullet


def parse(argv):
    parser = argparse.ArgumentParser(prog="spawn_model", description=__doc__.split("\n\n")[0])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("-param", help="parameter holding the URDF text")
    source.add_argument("-file", help="URDF file")
    parser.add_argument("-model", required=True, help="model name in the world")
    parser.add_argument("-urdf", action="store_true", help="accepted for gazebo_ros compatibility")
    parser.add_argument("-gazebo_namespace", default="", help="namespace of the world's services")
    parser.add_argument("-fixed", action="store_true", help="weld the model's base to the world")
    for axis in ("x", "y", "z", "R", "P", "Y"):
        parser.add_argument(f"-{axis}", type=float, default=0.0)
    parser.add_argument("-timeout", type=float, default=30.0, help="seconds to wait for the world")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    import rospy
    from geometry_msgs.msg import Pose

    from tf_node.srv import SpawnModel

    args = parse(rospy.myargv(sys.argv)[1:] if argv is None else argv)
    rospy.init_node("spawn_model", anonymous=True)
    if args.param is not None:
        if not rospy.has_param(args.param):
            rospy.logfatal("spawn_model: parameter %s is not set", rospy.resolve_name(args.param))
            return 2
        xml, path = rospy.get_param(args.param), ""
    else:
        xml, path = "", args.file
    service = f"{args.gazebo_namespace.rstrip('/')}/spawn_model" if args.gazebo_namespace else "spawn_model"
    try:
        rospy.wait_for_service(service, timeout=args.timeout)
    except rospy.ROSException:
        rospy.logfatal("spawn_model: no world answers on %s after %.0f s", rospy.resolve_name(service), args.timeout)
        return 1
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = args.x, args.y, args.z
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = pybullet.getQuaternionFromEuler([args.R, args.P, args.Y])
    res = rospy.ServiceProxy(service, SpawnModel)(args.model, xml, path, pose, args.fixed)
    if not res.success:
        rospy.logerr("spawn_model: %s", res.status_message)
        return 1
    rospy.loginfo("spawn_model: %s", res.status_message)
    return 0

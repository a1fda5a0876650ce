"""Transfer functions of the Van der Pol case study (thesis section 3.1): the Husky on the limit cycle.

# ---- This file is the user-editable part of the system. ----------------------------------------------
# tf_node loads it (config key ``transfer.files``), watches it and reloads it when it changes on disk, so
# you can edit it while the robot drives. Each function is plain Python; the decorators only say which
# topic feeds it and where its result goes. The framework makes the subscribers and publishers.
# Constants come from the config's ``transfer.params`` (argument ``params``), not from this file:
#   params["mu"]        the oscillator's damping (default 1.0)
#   params["steering"]  overrides of tf_node.studies.vdp.steering.SteeringConstants (equations 3.4, 3.5)
#   params["steer_with"] "network" (default) or "field": steer with the exact field instead of the network's
#                       output (the reference drive; the study records it into a bag to train from)
# Topics are relative: ``odom`` and ``cmd_vel`` resolve in each actor's namespace, so one file serves
# several Husky worlds. Leave the function signatures alone; change the bodies as you like.
# --------------------------------------------------------------------------------------------------------

The loop of one actor step, for each odometry message of the Husky:

    position(odom)                -> network input: the robot's (x, y) in the world
    oscillator_velocity(odom)     -> learning target: the exact field (3.1) at that position
    network(position)             -> predicted oscillator velocity
    steering(prediction, odom)    -> Twist: equations 3.3 to 3.5 on the robot's heading
"""
import numpy as np
import torch
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

from tf_node.studies.vdp.oscillator import field_xy
from tf_node.studies.vdp.steering import SteeringConstants, steer, yaw_from_quaternion
from tf_node.transfer import action, supervisor, world_state


@world_state("odom", Odometry)
def position(msg):
    """Network input: the Husky's position in the odom frame (the bullet world's odom is the world frame)."""
    p = msg.pose.pose.position
    # numpy, then a view: 1.3 us against torch.tensor's 3 us (a step online, a message when reading a bag)
    return torch.from_numpy(np.array([p.x, p.y], dtype=np.float32))


@supervisor("odom", Odometry)
def oscillator_velocity(msg, params):
    """Learning target: the exact oscillator velocity (3.1) at the robot's position, damping ``mu``.

    On the world-state topic itself, so tf_node pairs it with the very same message (exact pairing).
    """
    p = msg.pose.pose.position
    return torch.from_numpy(np.array(field_xy(p.x, p.y, float(params.get("mu", 1.0))), dtype=np.float32))


@action("cmd_vel", Twist)
def steering(output, msg, params):
    """Network output (oscillator velocity, world frame) -> steering command (equations 3.3 to 3.5).

    ``output`` is a 1-D CPU tensor: [x_dot, y_dot]. The heading is taken from the same odometry message
    the network saw, so command and state belong together.
    """
    constants = SteeringConstants.from_mapping(params.get("steering"))
    q = msg.pose.pose.orientation
    yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
    if params.get("steer_with", "network") == "field":
        p = msg.pose.pose.position
        velocity = field_xy(p.x, p.y, float(params.get("mu", 1.0)))
    else:
        velocity = (float(output[0]), float(output[1]))
    linear, angular = steer(velocity, yaw, constants)
    command = Twist()
    command.linear.x = linear
    command.angular.z = angular
    return command

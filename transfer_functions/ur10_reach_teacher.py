# ---------------------------------------------------------------------------------------------------------
# The teacher of the UR10 reaching study, for training from recordings (docs/bags.md): load it beside
# ur10_reach.py when the bag holds a planner's commands, e.g. the MoveIt! stand-in driving the arm.
#
# Supervisor: the planner's next waypoint, a one-point JointTrajectory on planner/waypoint stamped like the
# camera image it answers (so tf_node pairs the two by header stamp), in the arm's joint order.
# ---------------------------------------------------------------------------------------------------------
import torch
from trajectory_msgs.msg import JointTrajectory

from tf_node.transfer import supervisor


@supervisor("planner/waypoint", JointTrajectory)
def planner_waypoint(msg):
    """Learning target: the first point's six joint positions (model.output_shape = [6])."""
    return torch.tensor(msg.points[0].positions, dtype=torch.float32)

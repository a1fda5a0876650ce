# ---------------------------------------------------------------------------------------------------------
# Transfer functions of the UR10 reaching study (thesis case study 2, docs/reach.md).
#
# World state: the camera image of the bullet UR10 world (camera/image_raw, rgb8) with the latest joint
# states bound to it; the image is preprocessed with OpenCV (resize to params.image_size, scale, normalise,
# the same function the data set export uses), the joints are reordered to the arm's joint order.
# params.depth: true adds the camera's depth image (camera/depth/image_raw, 32FC1 m or 16UC1 mm) as a fourth
# image channel: one colour camera cannot tell how far away a 3 px sphere is (docs/reach.md).
# Action: the model output (6 joint positions) becomes a one-point JointTrajectory on arm_controller/command:
#   params.loop == "closed": the next waypoint, reached after params.step_seconds (re-planned every image);
#   params.loop == "open":   the goal in joint space, reached after params.goal_seconds.
# ---------------------------------------------------------------------------------------------------------
import rospy
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.studies.reach.dataset import net_inputs_from_msgs
from tf_node.transfer import action, latest, world_state

JOINT_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
               "wrist_3_joint")


@world_state("camera/image_raw", Image)
@latest("joints", "joint_states", JointState)
@latest("depth", "camera/depth/image_raw", Image)
def image_to_input(msg, joints, depth, params):
    """Camera image (+ latest depth image) + latest joint states -> (image (3 or 4, S, S), joints (6,));
    skipped until the joints (and the depth, with params.depth) have arrived."""
    return net_inputs_from_msgs(msg, joints, depth, params, JOINT_NAMES)


@action("arm_controller/command", JointTrajectory)
def output_to_trajectory(output, msg, params):
    """Model output (6 joint positions) -> a one-point trajectory, starting now."""
    seconds = float(params.get("step_seconds", 0.25) if params.get("loop", "closed") == "closed"
                    else params.get("goal_seconds", 3.0))
    point = JointTrajectoryPoint(positions=[float(v) for v in output], time_from_start=rospy.Duration(seconds))
    return JointTrajectory(joint_names=list(JOINT_NAMES), points=[point])

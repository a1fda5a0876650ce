# ---------------------------------------------------------------------------------------------------------
# Transfer functions of the UR10 reaching study (thesis case study 2, docs/reach.md).
#
# World state: the camera image of the bullet UR10 world (camera/image_raw, rgb8) with the latest joint
# states bound to it; the image is preprocessed with OpenCV (resize to params.image_size, scale, normalise,
# the same function the data set export uses), the joints are reordered to the arm's joint order.
# Action: the model output (6 joint positions) becomes a one-point JointTrajectory on arm_controller/command:
#   params.loop == "closed": the next waypoint, reached after params.step_seconds (re-planned every image);
#   params.loop == "open":   the goal in joint space, reached after params.goal_seconds.
# ---------------------------------------------------------------------------------------------------------
import numpy as np
import rospy
import torch
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.studies.reach.dataset import preprocess_image
from tf_node.transfer import action, latest, world_state

JOINT_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
               "wrist_3_joint")


def image_array(msg):
    """sensor_msgs/Image (rgb8 or bgr8) -> (H, W, 3) uint8 RGB."""
    data = np.frombuffer(msg.data, dtype=np.uint8)
    rgb = data.reshape(msg.height, msg.step)[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
    if msg.encoding == "bgr8":
        rgb = rgb[:, :, ::-1]
    elif msg.encoding != "rgb8":
        raise ValueError(f"camera image encoding {msg.encoding!r}: expected rgb8 or bgr8")
    return rgb


def joint_vector(msg):
    """sensor_msgs/JointState -> (6,) positions in JOINT_NAMES order."""
    index = {name: i for i, name in enumerate(msg.name)}
    return np.array([msg.position[index[name]] for name in JOINT_NAMES], dtype=np.float32)


@world_state("camera/image_raw", Image)
@latest("joints", "joint_states", JointState)
def image_to_input(msg, joints, params):
    """Camera image + latest joint states -> (image (3, S, S), joints (6,)); skipped until joints arrive."""
    if joints is None:
        return None
    image = preprocess_image(image_array(msg), int(params.get("image_size", 64)))
    return torch.from_numpy(image), torch.from_numpy(joint_vector(joints))


@action("arm_controller/command", JointTrajectory)
def output_to_trajectory(output, msg, params):
    """Model output (6 joint positions) -> a one-point trajectory, starting now."""
    seconds = float(params.get("step_seconds", 0.25) if params.get("loop", "closed") == "closed"
                    else params.get("goal_seconds", 3.0))
    point = JointTrajectoryPoint(positions=[float(v) for v in output], time_from_start=rospy.Duration(seconds))
    return JointTrajectory(joint_names=list(JOINT_NAMES), points=[point])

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
import numpy as np
import rospy
import torch
from sensor_msgs.msg import Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.studies.reach.dataset import preprocess_depth, preprocess_image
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


def depth_array(msg):
    """sensor_msgs/Image (32FC1 metres or 16UC1 millimetres, the two ROS depth conventions) -> (H, W) float m."""
    if msg.encoding == "32FC1":
        dtype, scale = np.dtype(np.float32), 1.0
    elif msg.encoding == "16UC1":
        dtype, scale = np.dtype(np.uint16), 0.001
    else:
        raise ValueError(f"depth image encoding {msg.encoding!r}: expected 32FC1 or 16UC1")
    dtype = dtype.newbyteorder(">" if msg.is_bigendian else "<")
    rows = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width * dtype.itemsize]
    return np.ascontiguousarray(rows).view(dtype).reshape(msg.height, msg.width).astype(np.float32) * scale


def joint_vector(msg):
    """sensor_msgs/JointState -> (6,) positions in JOINT_NAMES order."""
    index = {name: i for i, name in enumerate(msg.name)}
    return np.array([msg.position[index[name]] for name in JOINT_NAMES], dtype=np.float32)


@world_state("camera/image_raw", Image)
@latest("joints", "joint_states", JointState)
@latest("depth", "camera/depth/image_raw", Image)
def image_to_input(msg, joints, depth, params):
    """Camera image (+ latest depth image) + latest joint states -> (image (3 or 4, S, S), joints (6,));
    skipped until the joints (and the depth, with params.depth) have arrived."""
    use_depth = bool(params.get("depth", False))
    if joints is None or (use_depth and depth is None):
        return None
    size = int(params.get("image_size", 64))
    image = preprocess_image(image_array(msg), size)
    if use_depth:
        image = np.concatenate([image, preprocess_depth(depth_array(depth), size)])
    return torch.from_numpy(image), torch.from_numpy(joint_vector(joints))


@action("arm_controller/command", JointTrajectory)
def output_to_trajectory(output, msg, params):
    """Model output (6 joint positions) -> a one-point trajectory, starting now."""
    seconds = float(params.get("step_seconds", 0.25) if params.get("loop", "closed") == "closed"
                    else params.get("goal_seconds", 3.0))
    point = JointTrajectoryPoint(positions=[float(v) for v in output], time_from_start=rospy.Duration(seconds))
    return JointTrajectory(joint_names=list(JOINT_NAMES), points=[point])

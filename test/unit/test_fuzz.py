"""The fuzzer of the fault suite: every field of a message gets its bad values, and each message serialises
(so a real publisher can send it)."""
import io
import math

from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.ros.fuzz import LONG_ARRAY, LONG_STRING, WRONG_FRAME, variants


def test_every_float_of_a_twist_gets_nan_inf_and_1e38():
    found = {}
    for label, msg in variants(Twist):
        msg.serialize(io.BytesIO())
        found[label] = msg
    for part in ("linear", "angular"):
        for axis in "xyz":
            values = [getattr(getattr(found[f"{part}.{axis} = {v}"], part), axis)
                      for v in ("nan", "inf", "-inf", "1e+38", "-1e+38")]
            assert math.isnan(values[0]) and values[1:] == [math.inf, -math.inf, 1e38, -1e38]
    assert all(math.isnan(v) for v in (found["every float = nan"].linear.x, found["every float = nan"].angular.z))


def test_odometry_frames_strings_and_fixed_arrays():
    found = dict(variants(Odometry))
    for msg in found.values():
        msg.serialize(io.BytesIO())
        assert len(msg.pose.covariance) == 36  # a fixed array keeps its length: still serialisable
    assert found["header.frame_id = 'no_such_frame'"].header.frame_id == WRONG_FRAME
    assert found["child_frame_id = 10 kB string"].child_frame_id == LONG_STRING
    assert all(math.isnan(v) for v in found["pose.covariance = all nan"].pose.covariance)


def test_arrays_of_a_template_trajectory_empty_long_and_bad_at_their_length():
    template = JointTrajectory(joint_names=["a", "b"], points=[JointTrajectoryPoint(positions=[0.1, 0.2])])
    found = dict(variants(JointTrajectory, template))
    assert found["joint_names = empty"].joint_names == []
    assert len(found["joint_names = 10,000 strings"].joint_names) == LONG_ARRAY
    assert len(found["points = 10,000 elements"].points) == LONG_ARRAY
    bad = found["points.0.positions = 2 x 1e+38"]
    assert bad.joint_names == ["a", "b"] and bad.points[0].positions == [1e38, 1e38]
    assert template.points[0].positions == [0.1, 0.2]  # the template itself is untouched
    for msg in found.values():
        msg.serialize(io.BytesIO())

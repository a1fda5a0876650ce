"""The rviz marker builders without a master: geometry against the oscillator and the UR10's kinematics."""
import numpy as np
import pytest
from geometry_msgs.msg import Quaternion, Vector3
from visualization_msgs.msg import Marker

from tf_node.sim.thesis_ur10 import dh_forward_kinematics, thesis_ur10
from tf_node.studies.vdp.oscillator import field, limit_cycle
from tf_node.viz import markers


def test_field_arrows_point_along_the_field_with_one_length():
    bases = markers.field_grid(2.5, 5)
    arrows = markers.field_markers(bases, field(bases, 1.0), length=0.3)
    assert len(arrows) == 25 and {a.type for a in arrows} == {Marker.ARROW}
    for arrow, base in zip(arrows, bases):
        start, tip = (np.array([p.x, p.y]) for p in arrow.points)
        np.testing.assert_allclose(start, base)
        if np.linalg.norm(field(base, 1.0)) > 0:
            assert np.linalg.norm(tip - start) == pytest.approx(0.3)
            expected = field(base, 1.0) / np.linalg.norm(field(base, 1.0))
            np.testing.assert_allclose((tip - start) / 0.3, expected, atol=1e-9)
    assert len({(a.ns, a.id) for a in arrows}) == 25  # rviz keys markers by (ns, id)


def test_cycle_marker_is_closed_and_on_the_cycle():
    cycle = limit_cycle(1.0)[::50]
    marker = markers.limit_cycle_marker(cycle, "odom")
    points = np.array([[p.x, p.y] for p in marker.points])
    np.testing.assert_allclose(points[:-1], cycle)
    np.testing.assert_allclose(points[-1], cycle[0])


def test_path_trace_keeps_steps_and_breaks_at_jumps():
    trace = markers.PathTrace(step_m=0.1)
    for x in np.arange(0.0, 1.0, 0.01):
        trace.add(x, 0.0)
    trace.add(3.0, 3.0)  # a respawn
    trace.add(3.2, 3.0)
    segments = trace.segments()
    assert all(np.linalg.norm(np.subtract(b, a)) <= markers.JUMP_M for a, b in segments)
    assert segments[-1] == ((3.0, 3.0, 0.0), (3.2, 3.0, 0.0))
    assert ((0.9, 0.0, 0.0), (3.0, 3.0, 0.0)) not in segments
    assert len(trace.marker("p", "odom").points) == 2 * len(segments)


def test_net_target_is_the_worlds_forward_kinematics():
    """The markers node composes tf's world -> base_link with the DH chain; the URDF's chain in the bullet world
    (robot_state_publisher's computation) agrees."""
    arm = thesis_ur10()
    try:
        q = [0.3, -1.2, 1.4, -1.8, -1.57, 0.2]
        # a base that is neither at the origin nor unrotated, so the composition is really checked
        arm.world.set_model_state("ur10", (0.1, -0.2, 0.3), (0.0, 0.0, np.sin(0.35), np.cos(0.35)))
        position, orientation = arm.robot.link_pose("base_link")
        assert abs(orientation[2]) > 0.3
        base = markers.transform_matrix(Vector3(*position), Quaternion(*orientation))
        expected, _ = arm.forward_kinematics(q)
        np.testing.assert_allclose((base @ dh_forward_kinematics(q))[:3, 3], expected, atol=1e-9)
    finally:
        arm.close()


def test_markers_config_names_the_culprit_and_resolves_the_frame():
    from tf_node.typed_config import ConfigError

    assert markers.load_markers_config({}).resolved_frame() == "odom"
    assert markers.load_markers_config({"study": "reach", "frame_prefix": "arm/"}).resolved_frame() == "world"
    with pytest.raises(ConfigError, match="study"):
        markers.load_markers_config({"study": "gazebo"})
    with pytest.raises(ConfigError, match="unknown key perod_s"):
        markers.load_markers_config({"perod_s": 1.0})
    with pytest.raises(ConfigError, match="period_s"):
        markers.load_markers_config({"period_s": 0.0})
    with pytest.raises(ConfigError, match="node_config and checkpoint"):
        markers.load_markers_config({"study": "reach", "node_config": "config/reach_node.yaml"})

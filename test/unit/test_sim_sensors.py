"""The simulator's sensors (tf_node.sim.sensors) in small pybullet worlds: laser, IMU, cameras, contact,
scheduling and bad parameters (no ROS master; pybullet DIRECT)."""
import math
import time

import numpy as np
import pybullet
import pybullet_data
import pytest
from pybullet_utils.bullet_client import BulletClient

from tf_node.sim.outputs import CameraInfo, Contacts, Image, Imu, LaserScan
from tf_node.sim.sensors import (SENSOR_TYPES, CameraSensor, ContactSensor, DepthCameraSensor, ImuSensor, LaserSensor,
                                 Mount, P3dSensor, ParamError, Params, SensorError, build_sensor, sensor_rng)
from tf_node.sim.sensors.camera import OPTICAL_IN_BODY

STILL = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@pytest.fixture
def client():
    c = BulletClient(pybullet.DIRECT)
    c.setAdditionalSearchPath(pybullet_data.getDataPath())
    c.setGravity(0, 0, -9.81)
    c.loadURDF("plane.urdf")
    yield c
    c.disconnect()


def box(c, half, position, mass=0.0, rgba=None, orientation=(0, 0, 0, 1)):
    """A box body (a visual only when coloured: the cameras see coloured boxes)."""
    shape = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=list(half))
    visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba)) if rgba else -1
    return c.createMultiBody(mass, shape, visual, basePosition=list(position), baseOrientation=list(orientation))


def on_body(c, body, xyz=(0, 0, 0), rpy=(0, 0, 0), model=""):
    """A mount on a body's base (a createMultiBody base frame is its centre of mass)."""
    return Mount(c, body, -1, "base_link", lambda: c.getBasePositionAndOrientation(body),
                 lambda: c.getBaseVelocity(body), xyz, rpy, model=model, link_name="base_link")


def in_world(c, xyz=(0, 0, 0), rpy=(0, 0, 0)):
    return Mount(c, -1, -1, "world", lambda: ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)), lambda: STILL, xyz, rpy)


def make(name, type_name, params, mount, seed=0, **context):
    return build_sensor(name, type_name, params, mount, sensor_rng(seed, name), **context)


def index_of(scan, angle):
    return int(round((angle - scan.angle_min) / scan.angle_increment))


# ------------------------------------------------------------------------------------------------ laser
def laser_world(c):
    """The sensor's own body (a cube at the origin with a pillar 0.6 m to its left, both 0.5 m up), a box
    whose near face is 1.75 m ahead, one 2.75 m to the right, and behind the pillar a box at 3.75 m in front of
    a wider wall at 5.75 m."""
    cube = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.05, 0.05, 0.05])
    pillar = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.05, 0.05, 0.3])
    own = c.createMultiBody(0, cube, -1, [0, 0, 0.5], linkMasses=[0], linkCollisionShapeIndices=[pillar],
                            linkVisualShapeIndices=[-1], linkPositions=[[0, 0.6, 0]], linkOrientations=[[0, 0, 0, 1]],
                            linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
                            linkParentIndices=[0], linkJointTypes=[pybullet.JOINT_FIXED], linkJointAxis=[[0, 0, 1]])
    box(c, (0.25, 0.25, 0.5), (2.0, 0.0, 0.5))
    box(c, (0.25, 0.25, 0.5), (0.0, -3.0, 0.5))
    box(c, (1.0, 0.25, 0.5), (0.0, 6.0, 0.5))  # made first: pybullet lists its hit before the box's
    box(c, (0.25, 0.25, 0.5), (0.0, 4.0, 0.5))
    return own


def test_laser_ranges_at_their_angles_misses_inf_and_own_body_unseen(client):
    own = laser_world(client)
    sensor = make("front_laser", "laser", {"topicName": "scan", "frameName": "laser"}, on_body(client, own))
    scan, = sensor.sample(1.5)
    assert isinstance(scan, LaserScan) and (scan.topic, scan.frame_id, scan.stamp) == ("scan", "laser", 1.5)
    assert len(scan.ranges) == 360 and scan.intensities == []
    # Gazebo's rule: increment = (max - min) / (n - 1); the default full turn does not repeat its first ray
    assert scan.angle_min == pytest.approx(-math.pi) and scan.angle_increment == pytest.approx(math.radians(1.0))
    assert scan.angle_max == pytest.approx(math.pi - math.radians(1.0))
    assert (scan.range_min, scan.range_max, scan.scan_time) == (0.1, 10.0, pytest.approx(0.1))
    ranges = np.array(scan.ranges)
    assert ranges[index_of(scan, 0.0)] == pytest.approx(1.75, abs=0.02)
    assert ranges[index_of(scan, math.radians(5))] == pytest.approx(1.75 / math.cos(math.radians(5)), abs=0.02)
    assert ranges[index_of(scan, -math.pi / 2)] == pytest.approx(2.75, abs=0.02)
    # the pillar at +90 degrees (0.55 m away) is the sensor's own body: the nearest thing behind it is seen
    assert ranges[index_of(scan, math.pi / 2)] == pytest.approx(3.75, abs=0.02)
    assert ranges[index_of(scan, math.radians(95))] == pytest.approx(5.75 / math.cos(math.radians(5)), abs=0.02)
    for angle in (-math.pi, -3 * math.pi / 4, -math.pi / 4, math.pi / 4, 3 * math.pi / 4):
        assert ranges[index_of(scan, angle)] == math.inf
    assert np.all(ranges[np.isfinite(ranges)] > 1.7)  # nothing of the own body (cube, pillar) is in the scan
    # 0.5 m wide faces at 1.75 and 2.75 m span +-8.1 and +-5.2 degrees, 17 + 11 rays; the wall's 2 m at 5.75 m
    # +-9.9 degrees, 19 rays, 11 of them through the +-5.2 degrees of the pillar, 7 to the box in front
    assert np.isfinite(ranges).sum() == 17 + 11 + 19

    start = time.perf_counter()
    for _ in range(50):
        sensor.ranges()
    print(f"\nlaser, 360 rays: {(time.perf_counter() - start) / 50 * 1e3:.3f} ms per reading")


def test_laser_turns_with_its_mount_and_other_lasers_see_its_body(client):
    own = laser_world(client)
    # yawed a quarter turn left: the box ahead is at -90 degrees of the sensor, the pillar (and the box behind) ahead
    turned, = make("l", "laser", {}, on_body(client, own, rpy=(0, 0, math.pi / 2))).sample(0.0)
    assert turned.ranges[index_of(turned, -math.pi / 2)] == pytest.approx(1.75, abs=0.02)
    assert turned.ranges[index_of(turned, 0.0)] == pytest.approx(3.75, abs=0.02)
    # a laser on another body sees that body: from 0.3 m above a box at y = -1, looking left (+y), the cube's
    # face at y = -0.05 is 0.95 m away
    other = box(client, (0.05, 0.05, 0.05), (0.0, -1.0, 0.2))
    seen, = make("l", "laser", {"samples": 1, "min_angle": math.pi / 2, "max_angle": math.pi / 2},
                 on_body(client, other, xyz=(0, 0, 0.3))).sample(0.0)
    assert len(seen.ranges) == 1 and seen.ranges[0] == pytest.approx(0.95, abs=0.02)
    # SDF's horizontal resolution multiplies the readings
    fine, = make("l", "laser", {"samples": 90, "resolution": 2.0}, on_body(client, own)).sample(0.0)
    assert len(fine.ranges) == 180 and fine.angle_increment == pytest.approx(math.radians(2.0))
    assert fine.ranges[index_of(fine, 0.0)] == pytest.approx(1.75, abs=0.02)


def test_laser_noise_repeats_with_the_seed_and_has_the_asked_spread(client):
    box(client, (0.25, 2.0, 0.5), (3.0, 0.0, 0.5))  # a wall 2.75 m ahead, 4 m wide: +-36 degrees
    mount = in_world(client, xyz=(0, 0, 0.5))
    params = {"samples": 200, "min_angle": -1.0, "max_angle": 1.0, "noise": {"mean": 0.02, "stddev": 0.05}}
    clean = make("l", "laser", {k: v for k, v in params.items() if k != "noise"}, mount).sample(0.0)[0]
    hit = np.isfinite(clean.ranges)
    assert 100 < hit.sum() < 200 and hit[100]
    assert clean.ranges[100] == pytest.approx(2.75 / math.cos(clean.angle_min + 100 * clean.angle_increment),
                                              abs=0.02)
    noisy = make("l", "laser", params, mount, seed=3)
    readings = [np.array(noisy.sample(0.1 * k)[0].ranges) for k in range(20)]
    assert all(np.all(r[~hit] == math.inf) for r in readings)  # a miss stays a miss
    errors = np.concatenate([r[hit] - np.array(clean.ranges)[hit] for r in readings])
    assert abs(errors.std() - 0.05) < 0.004 and abs(errors.mean() - 0.02) < 0.004
    again = make("l", "laser", params, mount, seed=3)
    other = make("l", "laser", params, mount, seed=4)
    first = again.sample(0.0)[0].ranges
    assert first == make("l", "laser", params, mount, seed=3).sample(0.0)[0].ranges
    assert first != other.sample(0.0)[0].ranges
    again.reset(sensor_rng(3, "l"))
    assert again.sample(0.0)[0].ranges == first
    off = dict(params, noise={"type": "none", "stddev": 0.05})
    assert make("l", "laser", off, mount).sample(0.0)[0].ranges == clean.ranges


# -------------------------------------------------------------------------------------------------- imu
def test_imu_at_rest_reads_gravity_along_its_up_axis(client):
    base = box(client, (0.1, 0.1, 0.1), (0.3, 0.2, 0.1))
    level = make("imu", "imu", {}, on_body(client, base), gravity=(0.0, 0.0, -9.81))
    for now in (0.0, 0.1, 0.2):
        reading, = level.sample(now)
        assert isinstance(reading, Imu)
        np.testing.assert_allclose(reading.linear_acceleration, (0.0, 0.0, 9.81), atol=1e-6)
        np.testing.assert_allclose(reading.angular_velocity, (0.0, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(reading.orientation, (0, 0, 0, 1), atol=1e-12)
    assert reading.linear_acceleration_covariance == [0.0] * 9
    # rolled a quarter turn about x, the sensor's y is up; pitched a quarter turn down, its x is down
    rolled = make("imu", "imu", {}, on_body(client, base, rpy=(math.pi / 2, 0, 0)), gravity=(0.0, 0.0, -9.81))
    np.testing.assert_allclose(rolled.sample(0.0)[0].linear_acceleration, (0.0, 9.81, 0.0), atol=1e-6)
    pitched = make("imu", "imu", {}, on_body(client, base, rpy=(0, math.pi / 2, 0)), gravity=(0.0, 0.0, -9.81))
    reading, = pitched.sample(0.0)
    np.testing.assert_allclose(reading.linear_acceleration, (-9.81, 0.0, 0.0), atol=1e-6)
    np.testing.assert_allclose(np.array(client.getMatrixFromQuaternion(reading.orientation)).reshape(3, 3)[:, 0],
                               (0.0, 0.0, -1.0), atol=1e-9)
    # the world's gravity is the one read: on the moon, 1.62
    moon = make("imu", "imu", {}, on_body(client, base), gravity=(0.0, 0.0, -1.62))
    np.testing.assert_allclose(moon.sample(0.0)[0].linear_acceleration, (0.0, 0.0, 1.62), atol=1e-6)


def test_imu_on_a_spinning_body_reads_the_rate_and_the_centripetal_acceleration(client):
    client.setGravity(0, 0, 0)
    client.setTimeStep(0.005)
    body = box(client, (0.1, 0.1, 0.1), (0.0, 0.0, 2.0), mass=1.0)  # a cube: a steady spin about any axis
    client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
    client.resetBaseVelocity(body, (0, 0, 0), (0, 0, 2.0))
    flat = make("imu", "imu", {"update_rate": 50}, on_body(client, body, xyz=(0.5, 0, 0)), gravity=(0, 0, 0))
    rolled = make("imu", "imu", {}, on_body(client, body, xyz=(0.5, 0, 0), rpy=(math.pi / 2, 0, 0)),
                  gravity=(0, 0, 0))
    for k in range(10):
        now = 0.02 * k
        a, b = flat.sample(now)[0], rolled.sample(now)[0]
        for _ in range(4):
            client.stepSimulation()
    np.testing.assert_allclose(a.angular_velocity, (0.0, 0.0, 2.0), atol=1e-6)
    np.testing.assert_allclose(b.angular_velocity, (0.0, 2.0, 0.0), atol=1e-6)
    # w^2 r = 2 m/s^2 towards the axis, i.e. along -x of a sensor 0.5 m out on x; the mean over the last 20 ms
    # lags by half of it: 0.02 rad, 0.04 m/s^2 sideways
    assert a.linear_acceleration[0] == pytest.approx(-2.0, abs=0.01)
    assert abs(a.linear_acceleration[1]) < 0.05 and abs(a.linear_acceleration[2]) < 1e-6
    assert b.linear_acceleration[0] == pytest.approx(-2.0, abs=0.01)
    # after a reset there is no previous velocity: the first reading takes no acceleration
    flat.reset(sensor_rng(0, "imu"))
    assert flat.sample(0.2)[0].linear_acceleration == (0.0, 0.0, 0.0)
    for _ in range(4):
        client.stepSimulation()
    assert flat.sample(0.22)[0].linear_acceleration[0] == pytest.approx(-2.0, abs=0.01)


def test_imu_noise_and_covariances(client):
    base = box(client, (0.1, 0.1, 0.1), (0.0, 0.0, 0.1))
    params = {"updateRateHZ": 100, "gaussianNoise": 0.01, "linear_acceleration": {"noise": {"stddev": 0.2}}}
    imu = make("imu", "imu", params, on_body(client, base))
    assert imu.rate == 100.0
    readings = [imu.sample(0.01 * k)[0] for k in range(400)]
    gyro = np.array([r.angular_velocity for r in readings])
    accel = np.array([r.linear_acceleration for r in readings]) - (0.0, 0.0, 9.81)
    tilt = np.array([np.linalg.norm(r.orientation[:3]) * 2 for r in readings])  # rotation angle of the noise
    assert abs(gyro.std() - 0.01) < 0.001 and abs(accel.std() - 0.2) < 0.02
    assert 0.005 < np.median(tilt) < 0.03
    assert readings[0].angular_velocity_covariance == pytest.approx([1e-4, 0, 0, 0, 1e-4, 0, 0, 0, 1e-4])
    assert readings[0].linear_acceleration_covariance[::4] == pytest.approx([0.04] * 3)
    assert readings[0].orientation_covariance[::4] == pytest.approx([1e-4] * 3)
    repeat = make("imu", "imu", params, on_body(client, base))
    assert repeat.sample(0.0)[0].angular_velocity == readings[0].angular_velocity


# ---------------------------------------------------------------------------------------------- cameras
def test_camera_sees_a_red_box_with_its_depth_and_intrinsics(client):
    box(client, (0.25, 0.25, 0.25), (2.0, 0.0, 0.5), rgba=(1, 0, 0, 1))
    params = {"cameraName": "front", "frameName": "front_optical", "image": {"width": 80, "height": 60},
              "horizontal_fov": 1.2}
    camera = make("front_camera", "depth_camera", params, in_world(client, xyz=(0, 0, 0.5)))
    rgb, info, depth, depth_info = camera.sample(2.0)
    assert [o.topic for o in (rgb, info, depth, depth_info)] == ["front/image_raw", "front/camera_info",
                                                                 "front/depth/image_raw", "front/depth/camera_info"]
    assert all(o.frame_id == "front_optical" and o.stamp == 2.0 for o in (rgb, info, depth, depth_info))
    assert isinstance(rgb, Image) and rgb.encoding == "rgb8" and rgb.pixels.shape == (60, 80, 3)
    assert isinstance(depth, Image) and depth.encoding == "32FC1" and depth.pixels.shape == (60, 80)
    assert depth.pixels.dtype == np.float32
    centre = rgb.pixels[28:32, 38:42].reshape(-1, 3).astype(int)
    assert np.all(centre[:, 0] > 100) and np.all(centre[:, 1] < 40) and np.all(centre[:, 2] < 40)
    np.testing.assert_allclose(depth.pixels[28:32, 38:42], 1.75, atol=0.01)  # along the axis: a flat face
    assert np.all(depth.pixels[0] == np.inf)  # sky: no hit before far
    assert isinstance(info, CameraInfo) and (info.width, info.height) == (80, 60) and info.K == depth_info.K
    f = 40 / math.tan(0.6)
    assert info.K == pytest.approx([f, 0, 39.5, 0, f, 29.5, 0, 0, 1], rel=1e-9)
    assert info.P == pytest.approx([f, 0, 39.5, 0, 0, f, 29.5, 0, 0, 0, 1, 0], rel=1e-9)
    # the box's centre where the pinhole model puts it: the optical frame is z forward, x right, y down
    u, v = camera.optics.project(camera.pose(), [[1.75, 0.0, 0.5]])[0]
    assert (u, v) == pytest.approx((39.5, 29.5))
    transform, = camera.static_transforms()
    assert (transform.frame_id, transform.child_frame_id) == ("world", "front_optical")
    assert transform.static and transform.position == pytest.approx((0, 0, 0.5))
    assert abs(np.dot(transform.orientation, OPTICAL_IN_BODY)) == pytest.approx(1.0)  # q and -q: one rotation
    R = np.array(client.getMatrixFromQuaternion(transform.orientation)).reshape(3, 3)
    np.testing.assert_allclose(R, [[0, 0, 1], [-1, 0, 0], [0, -1, 0]], atol=1e-12)


def test_camera_looks_along_its_mount_x_and_images_left_up_as_left_up(client):
    box(client, (0.1, 0.1, 0.1), (-0.3, 2.0, 1.0), rgba=(0, 0, 1, 1))  # left of and above the optical axis
    # turned a quarter turn left, the camera at (0, 0, 0.5) looks along +y
    camera = make("cam", "camera", {}, in_world(client, xyz=(0, 0, 0.5), rpy=(0, 0, math.pi / 2)))
    rgb, info = camera.sample(0.0)
    assert rgb.pixels.shape == (64, 64, 3) and rgb.topic == "cam/image_raw" and info.topic == "cam/camera_info"
    blue = (rgb.pixels[:, :, 2] > 100) & (rgb.pixels[:, :, 0] < 40) & (rgb.pixels[:, :, 1] < 40)
    rows, cols = np.nonzero(blue)
    assert blue.sum() >= 4
    u, v = camera.optics.project(camera.pose(), [[-0.3, 1.9, 1.0]])[0]
    assert u < 31.5 and v < 31.5 and cols.mean() < 31.5 and rows.mean() < 31.5  # -x world is left of a +y gaze
    assert abs(cols.mean() - u) < 2.0 and abs(rows.mean() - v) < 2.0


def test_camera_noise_on_colour_and_depth(client):
    box(client, (0.25, 3.0, 3.0), (3.0, 0.0, 0.5), rgba=(0.5, 0.5, 0.5, 1))  # fills the view, mid-grey
    mount = in_world(client, xyz=(0, 0, 0.5))
    clean_rgb, _, clean_depth, _ = make("c", "depth_camera", {}, mount).sample(0.0)
    params = {"noise": {"stddev": 0.02}}
    noisy = make("c", "depth_camera", params, mount, seed=5)
    rgb, _, depth, _ = noisy.sample(0.0)
    mid = (clean_rgb.pixels > 20) & (clean_rgb.pixels < 235)
    assert mid.mean() > 0.5
    colour_error = (rgb.pixels.astype(float) - clean_rgb.pixels)[mid] / 255.0
    assert abs(colour_error.std() - 0.02) < 0.002
    depth_error = (depth.pixels - clean_depth.pixels).ravel()
    assert np.isfinite(clean_depth.pixels).all() and abs(depth_error.std() - 0.02) < 0.002
    again = make("c", "depth_camera", params, mount, seed=5).sample(0.0)
    np.testing.assert_array_equal(again[0].pixels, rgb.pixels)
    np.testing.assert_array_equal(again[2].pixels, depth.pixels)


def test_camera_image_sizes_and_render_cost(client):
    box(client, (0.25, 0.25, 0.25), (2.0, 0.0, 0.5), rgba=(1, 0, 0, 1))
    mount = in_world(client, xyz=(0, 0, 0.5))
    lines = []
    for width, height in ((64, 64), (320, 240)):
        for type_name in ("camera", "depth_camera"):
            camera = make("c", type_name, {"image": {"width": width, "height": height}}, mount)
            outputs = camera.sample(0.0)
            assert outputs[0].pixels.shape == (height, width, 3)
            start = time.perf_counter()
            for _ in range(3):
                camera.sample(0.0)
            lines.append(f"{type_name} {width}x{height}: {(time.perf_counter() - start) / 3 * 1e3:.1f} ms")
    print("\n" + "; ".join(lines) + " per reading")


# ---------------------------------------------------------------------------------------------- contact
def test_contact_reports_what_a_resting_box_touches_and_nothing_once_lifted(client):
    body = box(client, (0.1, 0.1, 0.1), (0.0, 0.0, 0.1), mass=1.0)
    for _ in range(50):
        client.stepSimulation()
    bumper = make("bumper", "contact", {}, on_body(client, body, model="crate"))
    assert bumper.topic == "bumper" and bumper.frame_id == "world" and bumper.static_transforms() == []
    reading, = bumper.sample(0.2)
    assert isinstance(reading, Contacts) and reading.frame_id == "world" and reading.stamp == 0.2
    state, = reading.states
    assert (state.collision1_name, state.collision2_name) == ("crate::base_link", "plane::planeLink")
    assert len(state.positions) == len(state.normals) == len(state.depths) >= 3
    np.testing.assert_allclose(np.array(state.positions)[:, 2], 0.0, atol=2e-3)
    np.testing.assert_allclose(state.normals, [(0.0, 0.0, 1.0)] * len(state.normals), atol=1e-9)
    assert all(d >= 0.0 for d in state.depths)
    np.testing.assert_allclose(state.total_force, (0.0, 0.0, 9.81), atol=0.3)  # the plane carries its weight
    client.resetBasePositionAndOrientation(body, (0, 0, 1.0), (0, 0, 0, 1))
    client.stepSimulation()
    assert bumper.sample(0.3)[0].states == []


class WithAPointAhead:
    """A client whose contact points also hold one that bullet keeps ahead of a touch: 4 mm apart, no force
    (it does when a resting box rocks; here it is made, to have one on every run)."""

    def __init__(self, client):
        self._client = client

    def __getattr__(self, name):
        return getattr(self._client, name)

    def getContactPoints(self, **filters):
        points = list(self._client.getContactPoints(**filters))
        ahead = list(points[0])
        ahead[5], ahead[8], ahead[9] = (9.0, 9.0, 9.0), 0.004, 0.0
        return points + [tuple(ahead)]


def test_contact_leaves_out_points_that_do_not_touch(client):
    body = box(client, (0.1, 0.1, 0.1), (0.0, 0.0, 0.1), mass=1.0)
    for _ in range(50):
        client.stepSimulation()
    touching = len(client.getContactPoints(bodyA=body))
    proxy = WithAPointAhead(client)
    bumper = make("bumper", "contact", {}, Mount(proxy, body, -1, "base_link", lambda: STILL, lambda: STILL))
    state, = bumper.sample(0.0)[0].states
    assert len(state.positions) == touching and (9.0, 9.0, 9.0) not in state.positions


def test_contact_of_one_link_or_all_links_with_the_worlds_names(client):
    cube = client.createCollisionShape(pybullet.GEOM_BOX, halfExtents=[0.1] * 3)
    body = client.createMultiBody(1.0, cube, -1, [0, 0, 0.1], linkMasses=[1.0], linkCollisionShapeIndices=[cube],
                                  linkVisualShapeIndices=[-1], linkPositions=[[1, 0, 0]],
                                  linkOrientations=[[0, 0, 0, 1]], linkInertialFramePositions=[[0, 0, 0]],
                                  linkInertialFrameOrientations=[[0, 0, 0, 1]], linkParentIndices=[0],
                                  linkJointTypes=[pybullet.JOINT_FIXED], linkJointAxis=[[0, 0, 1]])
    for _ in range(50):
        client.stepSimulation()
    names = {(body, -1): "cart::chassis", (body, 0): "cart::wheel", (0, -1): "ground::link"}

    def name_of(b, link):
        return names[(b, link)]

    def link_pose():
        return client.getLinkState(body, 0, computeForwardKinematics=True)[4:6]

    wheel = Mount(client, body, 0, "wheel", link_pose, lambda: STILL)
    only_wheel = make("b", "bumper", {"bumperTopicName": "wheel_bumper"}, wheel, name_of=name_of)
    everything = make("b", "contact", {"all_links": True}, on_body(client, body), name_of=name_of)
    assert only_wheel.topic == "wheel_bumper"
    assert [(s.collision1_name, s.collision2_name) for s in only_wheel.sample(0.0)[0].states] == [
        ("cart::wheel", "ground::link")]
    assert sorted(s.collision1_name for s in everything.sample(0.0)[0].states) == ["cart::chassis", "cart::wheel"]
    # in the sensor frame (the wheel's), the contacts are 0.1 m below it
    local = make("b", "contact", {"frameName": "wheel_bumper"}, wheel, name_of=name_of)
    state, = local.sample(0.0)[0].states
    np.testing.assert_allclose(np.array(state.positions)[:, 2], -0.1, atol=2e-3)
    assert local.static_transforms()[0].child_frame_id == "wheel_bumper"
    with pytest.raises(SensorError, match="sensor 'b': model: a contact sensor needs a body"):
        make("b", "contact", {}, in_world(client))


# ----------------------------------------------------------------------------------- scheduling, params
def test_due_gives_one_reading_per_period_of_sim_time(client):
    mount = in_world(client)

    def readings(rate, seconds, period=0.02):
        sensor = make("s", "laser", {"update_rate": rate}, mount)
        return sum(sensor.due(k * period) for k in range(int(round(seconds / period))))

    assert readings(10, 1.0) == 10
    assert readings(7, 2.0) == 14  # not a divisor of the control rate: at the first period after each 1/7 s
    assert readings(0, 1.0) == 50  # 0: every control period
    assert readings(100, 1.0) == 50  # faster than the control rate: once a period
    sensor = make("s", "imu", {"update_rate": 10}, mount)
    assert sensor.due(5.0) and not sensor.due(5.04) and sensor.due(5.1)
    sensor.reset(sensor_rng(0, "s"))
    assert sensor.due(0.0)  # a reset world starts the schedule again


def test_every_type_is_registered():
    assert set(SENSOR_TYPES) == {"camera", "depth_camera", "laser", "ray", "gpu_ray", "imu", "contact", "bumper",
                                 "p3d", "ground_truth", "pose"}
    assert SENSOR_TYPES["gpu_ray"] is LaserSensor and SENSOR_TYPES["bumper"] is ContactSensor
    assert SENSOR_TYPES["ground_truth"] is P3dSensor
    assert SENSOR_TYPES["depth_camera"] is DepthCameraSensor and issubclass(DepthCameraSensor, CameraSensor)
    assert SENSOR_TYPES["imu"] is ImuSensor


@pytest.mark.parametrize("type_name, params, match", [
    ("laser", {"update_rate": -1.0}, "sensor 'front': update_rate: must be >= 0"),
    ("laser", {"samples": 0}, "sensor 'front': samples: must be >= 1"),
    ("laser", {"samples": 20000}, "sensor 'front': samples: samples x resolution must give 1 to 16384 readings"),
    ("laser", {"resolution": 0.0}, "sensor 'front': resolution: samples x resolution must give 1 to 16384"),
    ("laser", {"min_angle": 1.0, "max_angle": 1.0}, "sensor 'front': max_angle: must be > min_angle"),
    ("laser", {"min_angle": 1.0, "max_angle": -1.0}, "sensor 'front': max_angle: must be > min_angle"),
    ("laser", {"range": {"min": 2.0, "max": 1.0}}, "sensor 'front': range/max: must be > range/min"),
    ("laser", {"noise": {"stddev": -0.1}}, "sensor 'front': noise/stddev: must be >= 0"),
    ("laser", {"samples": "many"}, "sensor 'front': samples: expected an integer"),
    ("camera", {"image": {"width": 0}}, "sensor 'front': image/width: must be >= 1 pixel"),
    ("depth_camera", {"clip": {"near": 1.0, "far": 0.5}}, "sensor 'front': clip/far: must be > near"),
    ("camera", {"horizontal_fov": 3.2}, "sensor 'front': horizontal_fov: must be in"),
    ("camera", {"noise": {"type": "salt"}}, "sensor 'front': noise/type: unknown noise type 'salt'"),
    ("imu", {"gaussianNoise": -1.0}, "sensor 'front': gaussianNoise: must be >= 0"),
    ("imu", {"update_rate": 10, "updateRateHZ": 20}, "sensor 'front': updateRateHZ: is an alias"),
    ("imu", {"angular_velocity": {"noise": {"stddev": -1}}}, "angular_velocity/noise/stddev: must be >= 0"),
    ("sonar", {}, r"sensor 'front': type: unknown sensor type 'sonar' \(known: bumper, camera, contact, "
                  r"depth_camera, gpu_ray, ground_truth, imu, laser, p3d, pose, ray\)"),
])
def test_bad_parameters_name_the_sensor_and_the_key(client, type_name, params, match):
    with pytest.raises(SensorError, match=match):
        make("front", type_name, params, in_world(client))


def test_sensors_built_directly_raise_param_errors(client):
    with pytest.raises(ParamError, match="sensor 'front': samples: must be >= 1"):
        LaserSensor("front", Params("sensor 'front'", {"samples": -3}), in_world(client), sensor_rng(0, "front"))
    with pytest.raises(SensorError, match="sensor 'front': gravity: expected 3 finite numbers"):
        ImuSensor("front", Params("sensor 'front'", {}), in_world(client), sensor_rng(0, "front"), gravity=(0, 9.8))


# -------------------------------------------------------------------------------------------------- p3d
def test_p3d_gives_the_pose_and_the_instant_or_mean_twist_in_either_frame(client):
    client.setGravity(0, 0, 0)
    client.setTimeStep(0.005)
    yaw = math.pi / 2
    body = box(client, (0.1, 0.1, 0.1), (1.0, 2.0, 3.0), mass=1.0,
               orientation=client.getQuaternionFromEuler((0, 0, yaw)))
    client.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0)
    client.resetBaseVelocity(body, (0.5, 0, 0), (0, 0, 0.3))  # along world x, turning left
    gazebo = make("gt", "p3d", {"update_rate": 50, "topicName": "odom"}, on_body(client, body))
    body_mean = make("gt2", "ground_truth", {"twist_frame": "body", "twist_mean": True, "frameName": "odom"},
                     on_body(client, body))
    world_mean = make("gt3", "p3d", {"twist_mean": True}, on_body(client, body))
    assert gazebo.rate == 50 and gazebo.static_transforms() == []
    first, first_mean = gazebo.sample(0.0)[0], body_mean.sample(0.0)[0]
    world_mean.sample(0.0)
    assert (first.topic, first.frame_id, first.child_frame_id) == ("odom", "world", "base_link")
    assert first_mean.frame_id == "odom"
    np.testing.assert_allclose(first.position, (1.0, 2.0, 3.0), atol=1e-9)
    np.testing.assert_allclose(first.linear, (0.5, 0, 0), atol=1e-9)  # Gazebo's: world frame, instant
    # the first mean reading has no interval: the instant, turned into the body (facing +y: world x is its -y)
    np.testing.assert_allclose(first_mean.linear, (0.0, -0.5, 0.0), atol=1e-9)
    np.testing.assert_allclose(first_mean.angular, (0.0, 0.0, 0.3), atol=1e-9)
    for _ in range(4):
        client.stepSimulation()
    later = body_mean.sample(0.02)[0]
    # the world frame's mean: the body's straight path along world x, whatever it turned meanwhile
    np.testing.assert_allclose(world_mean.sample(0.02)[0].linear, (0.5, 0.0, 0.0), atol=1e-4)
    speed = math.hypot(*later.linear[:2])
    assert speed == pytest.approx(0.5, rel=1e-3) and later.angular[2] == pytest.approx(0.3, rel=1e-3)
    # a teleport is not motion: the next mean starts at the new pose, not across the jump
    client.resetBasePositionAndOrientation(body, (5.0, 5.0, 3.0), client.getQuaternionFromEuler((0, 0, yaw)))
    client.resetBaseVelocity(body, (0.5, 0, 0), (0, 0, 0.3))  # as set_model_state: a pose and a twist
    body_mean.teleported(0.02)
    for _ in range(4):
        client.stepSimulation()
    after = body_mean.sample(0.04)[0]
    assert math.hypot(*after.linear[:2]) == pytest.approx(0.5, rel=1e-2)


def test_p3d_noise_is_on_the_twist_from_the_seed_and_bad_keys_are_named(client):
    body = box(client, (0.1, 0.1, 0.1), (0.0, 0.0, 0.1))
    readings = [make("gt", "p3d", {"gaussianNoise": 0.01}, on_body(client, body), seed=3).sample(0.0)[0]
                for _ in range(2)]
    assert readings[0].linear == readings[1].linear != (0.0, 0.0, 0.0)
    np.testing.assert_allclose(readings[0].position, (0.0, 0.0, 0.1), atol=1e-9)  # the pose is exact
    assert readings[0].twist_covariance[0] == pytest.approx(1e-4) and readings[0].twist_covariance[35] == pytest.approx(1e-4)
    for params, message in (({"twist_frame": "map"}, "twist_frame"), ({"gaussianNoise": -1.0}, "gaussianNoise"),
                            ({"updateRate": 5, "update_rate": 5}, "alias")):
        with pytest.raises(SensorError, match=message):
            make("gt", "p3d", params, on_body(client, body))

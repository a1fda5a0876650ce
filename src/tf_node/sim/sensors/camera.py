"""Pinhole cameras rendered with pybullet's ER_TINY_RENDERER (no GPU, no display), ROS-free: the optics shared
with the UR10 world's fixed camera, and the ``camera`` / ``depth_camera`` sensors mounted on a link.

    - {name: wrist_camera, type: depth_camera, model: ur10, link: ee_link, xyz: [0.05, 0, 0], update_rate: 10,
       cameraName: wrist, frameName: wrist_optical_frame, horizontal_fov: 1.047, image: {width: 64, height: 64},
       clip: {near: 0.05, far: 10.0}, noise: {mean: 0.0, stddev: 0.0}}

publishes ``wrist/image_raw`` (rgb8), ``wrist/camera_info``, and for ``depth_camera`` also
``wrist/depth/image_raw`` (32FC1, metres along the optical axis) and ``wrist/depth/camera_info``: the topic
names and defaults of gazebo_ros's camera and openni_kinect plugins (``imageTopicName``,
``cameraInfoTopicName``, ``depthImageTopicName``, ``depthImageCameraInfoTopicName``; no point cloud).

**Frames.** The mount (``xyz``/``rpy`` on the link) places the camera body as Gazebo's sensor ``<pose>`` does:
it looks along its +x axis with +z up. ``frameName`` (default: the sensor's name) is the *optical* frame, z
forward, x right, y down, the frame the images and CameraInfo are in, as gazebo_ros_camera's ``frameName`` is
the images' header frame (a Gazebo user names the optical frame there). ``static_transforms()`` therefore gives
link -> ``frameName`` as the mount offset composed with the fixed optical rotation, so that rviz and
image_geometry project the image correctly without a separately named body frame.

**Noise** (``noise: {mean, stddev}``) is Gazebo's camera noise: Gaussian, added to every colour channel of
every pixel in [0, 1] units, then clamped to [0, 1]; the depth camera draws noise of the same mean and stddev,
in metres, for every depth (then clamped to [near, far]), as Gazebo's depth camera applies its ``<noise>``.
**No hit**: depth is +inf where a pixel shows no body before ``far`` (REP 117's "no return"; depth_image_proc
treats it as invalid, like openni_kinect's NaN).

**Defaults**: ``horizontal_fov`` 1.047 rad, ``clip`` 0.05 .. 10 m, ``image`` 64 x 64 rather than SDF's
320 x 240: the tiny renderer takes about 1 ms a reading for 64 x 64 and 14 ms for 320 x 240 (one core), the
latter 70 % of a 20 ms control period whenever it is due.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np
import pybullet

from ..outputs import CameraInfo, Image, Output, Transform
from .base import Mount, Params, Sensor, register
from .noise import gaussian_noise

OPTICAL_IN_BODY = (-0.5, 0.5, -0.5, 0.5)
"""Rotation (x, y, z, w) of an optical frame (z forward, x right, y down) in its camera body frame (x forward,
z up): the ``camera_link -> camera_optical_frame`` of every ROS camera description."""


def quaternion_from_matrix(R: np.ndarray) -> Tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of a rotation matrix."""
    m = R
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return (x, y, z, w)


@dataclass
class CameraIntrinsics:
    """Pinhole intrinsics of the rendered image (CameraInfo K; pixel centres at integer coordinates)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @property
    def K(self) -> List[float]:
        """Row-major 3x3 camera matrix."""
        return [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]

    @property
    def P(self) -> List[float]:
        """Row-major 3x4 projection matrix (no stereo baseline)."""
        return [self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0]


@dataclass
class CameraPose:
    """Where a camera is and where it looks: its rotations in the world and pybullet's view matrix."""

    position: Tuple[float, ...]
    optical_rotation: np.ndarray
    """World rotation of the optical frame (columns: x right, y down, z forward)."""
    link_rotation: np.ndarray
    """World rotation of the camera body (columns: x forward, y left, z up)."""
    view_matrix: Sequence[float]


def look_at(eye: Sequence[float], target: Sequence[float], up: Sequence[float]) -> CameraPose:
    """The pose of a camera at ``eye`` whose optical axis goes through ``target``, with ``up`` appearing up.
    Raises ValueError when the axis is undefined (eye = target) or parallel to ``up``."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    forward = target - eye
    if np.linalg.norm(forward) == 0:
        raise ValueError("eye and target coincide")
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("up is parallel to the optical axis")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return CameraPose(position=tuple(eye), optical_rotation=np.column_stack([right, down, forward]),
                      link_rotation=np.column_stack([forward, -right, -down]),
                      view_matrix=pybullet.computeViewMatrix(list(eye), list(target), list(up)))


class PinholeOptics:
    """Image size, vertical field of view and clip planes: pybullet's projection matrix, the intrinsics of the
    image it renders (square pixels), and one render as colour and depth."""

    def __init__(self, width: int, height: int, fov_deg: float, near: float, far: float):
        self.width, self.height, self.near, self.far = width, height, near, far
        self.projection_matrix = pybullet.computeProjectionMatrixFOV(fov_deg, width / height, near, far)
        f = height / (2.0 * math.tan(math.radians(fov_deg) / 2.0))
        self.intrinsics = CameraIntrinsics(width, height, f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    def render(self, client, view_matrix: Sequence[float]) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB (height, width, 3) uint8, OpenGL's depth buffer (height, width) float64 in [0, 1], and where a
        body was drawn (height, width) bool (False: nothing before ``far``), of one ER_TINY_RENDERER render from
        a BulletClient."""
        _, _, rgba, zbuffer, segmentation = client.getCameraImage(
            self.width, self.height, view_matrix, self.projection_matrix, renderer=pybullet.ER_TINY_RENDERER)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3].copy()
        z = np.asarray(zbuffer, dtype=np.float64).reshape(self.height, self.width)
        return rgb, z, np.asarray(segmentation).reshape(self.height, self.width) >= 0

    def linear_depth(self, z: np.ndarray) -> np.ndarray:
        """Metres along the optical axis from the depth buffer: OpenGL's buffer is non-linear in [0, 1]; this
        inverts the perspective projection's z mapping (about ``far`` where nothing was hit)."""
        return self.far * self.near / (self.far - (self.far - self.near) * z)

    def project(self, pose: CameraPose, points_world: Sequence[Sequence[float]]) -> np.ndarray:
        """Pixel coordinates (u, v) of world points (N, 3) -> (N, 2); NaN for points behind the camera."""
        pts = np.atleast_2d(np.asarray(points_world, dtype=np.float64))
        cam = (pts - np.asarray(pose.position)) @ pose.optical_rotation  # world -> optical frame
        k = self.intrinsics
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.column_stack([k.fx * cam[:, 0] / cam[:, 2] + k.cx, k.fy * cam[:, 1] / cam[:, 2] + k.cy])
        uv[cam[:, 2] <= 0] = np.nan
        return uv


@register("camera")
class CameraSensor(Sensor):
    """An RGB camera on a link (gazebo_ros_camera): rgb8 Image and CameraInfo, looking along the mount's +x."""

    default_rate = 10.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        super().__init__(name, params, mount, rng)
        self.camera_name = params.get("cameraName", str, name)
        image = params.sub("image")
        width, height = image.get("width", int, 64), image.get("height", int, 64)
        for key, value in (("width", width), ("height", height)):
            if value < 1:
                raise image.error(key, f"must be >= 1 pixel, got {value}")
        self.horizontal_fov = params.get("horizontal_fov", float, 1.047)
        if not 0.0 < self.horizontal_fov < math.pi:
            raise params.error("horizontal_fov", f"must be in (0, pi) radians, got {self.horizontal_fov}")
        clip = params.sub("clip")
        near, far = clip.get("near", float, 0.05), clip.get("far", float, 10.0)
        if not near > 0.0:
            raise clip.error("near", f"must be > 0, got {near}")
        if not far > near:
            raise clip.error("far", f"must be > near ({near}), got {far}")
        self.noise_mean, self.noise_stddev = gaussian_noise(params.sub("noise"))
        vertical_fov = 2.0 * math.atan(math.tan(self.horizontal_fov / 2.0) * height / width)
        self.optics = PinholeOptics(width, height, math.degrees(vertical_fov), near, far)
        self.topic = f"{self.camera_name}/{params.get('imageTopicName', str, 'image_raw')}"
        self.info_topic = f"{self.camera_name}/{params.get('cameraInfoTopicName', str, 'camera_info')}"

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """K and P of the images (fx = fy = (width / 2) / tan(horizontal_fov / 2))."""
        return self.optics.intrinsics

    def pose(self) -> CameraPose:
        """The camera's pose now: the mount's, looking along its +x with its +z up."""
        position, orientation = self.mount.pose()
        R = np.array(self.mount.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        return look_at(position, np.asarray(position) + R[:, 0], R[:, 2])

    def camera_info(self, topic: str, now: float) -> CameraInfo:
        k = self.optics.intrinsics
        return CameraInfo(topic=topic, stamp=now, frame_id=self.frame_id, width=k.width, height=k.height, K=k.K,
                          P=k.P)

    def render(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One render from the camera's pose now: RGB, depth buffer, hit mask (see PinholeOptics.render)."""
        return self.optics.render(self.mount.client, self.pose().view_matrix)

    def sample(self, now: float) -> List[Output]:
        return self._colour_outputs(self.render()[0], now)

    def _colour_outputs(self, rgb: np.ndarray, now: float) -> List[Output]:
        if self.noise_stddev != 0.0 or self.noise_mean != 0.0:
            colour = rgb / 255.0 + self.gaussian(rgb.shape, self.noise_stddev, self.noise_mean)
            rgb = np.rint(np.clip(colour, 0.0, 1.0) * 255.0).astype(np.uint8)
        return [Image(topic=self.topic, stamp=now, frame_id=self.frame_id, encoding="rgb8", pixels=rgb),
                self.camera_info(self.info_topic, now)]

    def static_transforms(self) -> List[Transform]:
        """link -> optical frame: the mount offset composed with the optical rotation (see the module's doc)."""
        c = self.mount.client
        position, orientation = c.multiplyTransforms(self.mount.xyz, self.mount.orientation, (0.0, 0.0, 0.0),
                                                     OPTICAL_IN_BODY)
        return [Transform(topic="tf_static", stamp=0.0, frame_id=self.mount.parent_frame,
                          child_frame_id=self.frame_id, position=tuple(position), orientation=tuple(orientation),
                          static=True)]


@register("depth_camera")
class DepthCameraSensor(CameraSensor):
    """An RGB-D camera (gazebo_ros_openni_kinect, the depth camera plugin): the camera's outputs and, of the same
    render, a 32FC1 depth image in metres along the optical axis with its CameraInfo."""

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        super().__init__(name, params, mount, rng)
        self.depth_topic = f"{self.camera_name}/{params.get('depthImageTopicName', str, 'depth/image_raw')}"
        self.depth_info_topic = (f"{self.camera_name}/"
                                 f"{params.get('depthImageCameraInfoTopicName', str, 'depth/camera_info')}")

    def sample(self, now: float) -> List[Output]:
        rgb, z, hit = self.render()
        return self._colour_outputs(rgb, now) + self._depth_outputs(z, hit, now)

    def _depth_outputs(self, z: np.ndarray, hit: np.ndarray, now: float) -> List[Output]:
        o = self.optics
        depth = o.linear_depth(z)
        if self.noise_stddev != 0.0 or self.noise_mean != 0.0:
            depth = np.clip(depth + self.gaussian(depth.shape, self.noise_stddev, self.noise_mean), o.near, o.far)
        depth[~hit] = math.inf
        return [Image(topic=self.depth_topic, stamp=now, frame_id=self.frame_id, encoding="32FC1",
                      pixels=depth.astype(np.float32)),
                self.camera_info(self.depth_info_topic, now)]


__all__ = ["OPTICAL_IN_BODY", "CameraIntrinsics", "CameraPose", "CameraSensor", "DepthCameraSensor",
           "PinholeOptics", "look_at", "quaternion_from_matrix"]

"""A contact sensor (gazebo_ros_bumper on a ``contact`` sensor), ROS-free: what the mounted link touches.

    - {name: bumper, type: contact, model: husky, link: front_bumper_link, update_rate: 20,
       bumperTopicName: front_bumper, all_links: false}

Each reading is one ``Contacts`` with a ``Contact`` per touching pair: ``collision1_name`` is the sensor's
link, ``collision2_name`` what it touches, both ``model::link``. The names come from the keyword argument
``name_of(body, link) -> "model::link"`` (``build_sensor`` passes the world's, which knows the models' names);
without one, pybullet's names (the body's and the link's URDF names), with the mount's ``model`` and
``link_name`` for its own where given.

The pairs are bullet's contact points from the last physics step on the mount's link (every link of the body
with ``all_links: true``) that touch: penetrating (distance <= 0) or pushing (normal force > 0), not the
points bullet keeps within its contact margin ahead of a touch. Per pair: ``positions`` are the points on the
sensor's link, ``normals`` point from the other body towards the sensor's link (bullet's normal on B),
``depths`` are penetrations (>= 0, metres), and ``total_force`` is the sum of the normal forces on the
sensor's link as a vector (N; friction is left out: bullet's friction directions carry no body's sign).

Frame: ``frameName`` defaults to ``world`` (gazebo_ros_bumper's default): positions, normals and forces in the
world frame, and no transform of the sensor's own on /tf_static. Any other ``frameName`` is the sensor frame
(the mount), in which they are then given. ``bumperTopicName`` is the topic (else ``topicName``, else the
sensor's name).
"""
from __future__ import annotations

from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from ..outputs import Contact, Contacts, Output, Transform
from .base import Mount, Params, Sensor, SensorError, register

WORLD = "world"

NameOf = Callable[[int, int], str]


def pybullet_names(client, mount: Optional[Mount] = None) -> NameOf:
    """``name_of`` from pybullet's names: the body's URDF name (``body<id>`` when it has none) and the link's;
    for the mount's body its ``model`` and for the mount's link its ``link_name``, where given."""
    def name_of(body: int, link: int) -> str:
        base_name, body_name = (n.decode() for n in client.getBodyInfo(body))
        model = body_name or f"body{body}"
        link_name = base_name if link < 0 else client.getJointInfo(body, link)[12].decode()
        if mount is not None and body == mount.body:
            model = mount.model or model
            link_name = mount.link_name if link == mount.link and mount.link_name else link_name
        return f"{model}::{link_name}"
    return name_of


@register("contact", "bumper")
class ContactSensor(Sensor):
    """The touching pairs of a body's link (or of all its links)."""

    default_rate = 10.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator, *,
                 name_of: Optional[NameOf] = None):
        super().__init__(name, params, mount, rng)
        if mount.body < 0:
            raise SensorError(f"{params.owner}: model: a contact sensor needs a body to be mounted on")
        self.all_links = params.get("all_links", bool, False)
        self.topic = params.get("bumperTopicName", str, self.topic)
        self.frame_id = params.get("frameName", str, WORLD)
        self.name_of = name_of or pybullet_names(mount.client, mount)

    def contacts(self) -> List[Contact]:
        """The touching pairs now (bullet's contact points of the last physics step), in bullet's order, in the
        world frame."""
        m = self.mount
        if self.all_links:
            points = m.client.getContactPoints(bodyA=m.body)
        else:
            points = m.client.getContactPoints(bodyA=m.body, linkIndexA=m.link)
        pairs: Dict[Tuple[int, int, int], Contact] = {}
        for (_, _, body_b, link_a, link_b, on_a, _, normal_on_b, distance, normal_force, *_) in points:
            if distance > 0.0 and normal_force <= 0.0:
                continue
            key = (link_a, body_b, link_b)
            pair = pairs.get(key)
            if pair is None:
                pair = pairs[key] = Contact(self.name_of(m.body, link_a), self.name_of(body_b, link_b))
            pair.positions.append(tuple(on_a))
            pair.normals.append(tuple(normal_on_b))
            pair.depths.append(max(0.0, -distance))
            pair.total_force = tuple(np.add(pair.total_force, normal_force * np.asarray(normal_on_b)))
        return list(pairs.values())

    def sample(self, now: float) -> List[Output]:
        states = self.contacts()
        if self.frame_id != WORLD:
            position, orientation = self.mount.pose()
            R = np.array(self.mount.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
            origin = np.asarray(position)
            for state in states:
                state.positions = [tuple((np.asarray(p) - origin) @ R) for p in state.positions]
                state.normals = [tuple(np.asarray(n) @ R) for n in state.normals]
                state.total_force = tuple(np.asarray(state.total_force) @ R)
        for state in states:
            state.positions = [tuple(float(v) for v in p) for p in state.positions]
            state.normals = [tuple(float(v) for v in n) for n in state.normals]
            state.total_force = tuple(float(v) for v in state.total_force)
        return [Contacts(topic=self.topic, stamp=now, frame_id=self.frame_id, states=states)]

    def static_transforms(self) -> List[Transform]:
        """None in the world frame; else the sensor frame on its link."""
        return [] if self.frame_id == WORLD else super().static_transforms()


__all__ = ["ContactSensor", "pybullet_names"]

#!/usr/bin/env python3
"""Checks of robot_world.test over ROS only (the controllers' and sensors' topics, the world's services, tf):
the rates of the Husky's laser scan and the Panda's joint_states (hztest's checks, measured first, side by side,
on the untouched world), the Panda's arm reaches a trajectory's points on time and its fingers a group command,
the iiwa under effort control reaches its goal, the Husky's laser sees its obstacles at their known distances,
its IMU at rest reads gravity, its bumper its wheels on the ground, the scene camera sees the red cube, every
link of every robot is in tf."""
import math
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image, Imu, JointState, LaserScan
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.msg import ContactsState, JointTrajectoryControllerState
from tf_node.sim.description import RobotDescription
from tf_node.srv import GetLinkState
from tf_node.testing.topics import RateCheck
from tf_node.testing.waiting import wait_for

PKG = "tf_node"
PANDA_ARM = [f"panda_joint{i}" for i in range(1, 8)]
IIWA_ARM = [f"lbr_iiwa_joint_{i}" for i in range(1, 8)]
LASER_HEIGHT = 0.35  # config/robots/husky_sensors.yaml: the laser's offset above base_link
HUSKY_Y = 6.0        # robot_world.test puts the Husky at y = 6 m; obstacles: test/rostest/robot_world.yaml


class JointRecorder:
    """Every joint_states message of one robot, with its stamp (sim time)."""

    def __init__(self, topic: str):
        self.lock = threading.Lock()
        self.samples = []
        rospy.Subscriber(topic, JointState, self._on, queue_size=200)

    def _on(self, msg):
        with self.lock:
            self.samples.append((msg.header.stamp.to_sec(), dict(zip(msg.name, msg.position))))

    def latest(self):
        with self.lock:
            return self.samples[-1] if self.samples else None

    def at(self, t: float):
        """The first sample at or after sim time t (None if not yet)."""
        with self.lock:
            for stamp, positions in self.samples:
                if stamp >= t - 1e-6:
                    return stamp, positions
        return None


def trajectory(names, points, start: float) -> JointTrajectory:
    """Points at rest (zero velocities: cubic segments), as a planner gives them; start at sim time ``start``."""
    msg = JointTrajectory(joint_names=list(names))
    msg.header.stamp = rospy.Time.from_sec(start)
    for positions, t in points:
        msg.points.append(JointTrajectoryPoint(positions=list(positions), velocities=[0.0] * len(positions),
                                               time_from_start=rospy.Duration(t)))
    return msg


class RobotWorldChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("robot_world_checks")
        # hztest's parameters as the two hztest elements had them; watched from here on, read by test_0_*
        # (typed: the checks below subscribe to the same topics, and rospy gives them all the first one's type)
        cls.rates = {"scan": RateCheck("/husky/scan", hz=10.0, hzerror=3.0, test_duration=3.0, wait_time=40.0,
                                       data_class=LaserScan),
                     "panda_joint_states": RateCheck("/panda/joint_states", hz=50.0, hzerror=12.0, test_duration=3.0,
                                                     wait_time=40.0, data_class=JointState)}
        rospy.wait_for_service("/sim/get_link_state", timeout=60.0)
        cls.link_state = rospy.ServiceProxy("/sim/get_link_state", GetLinkState)
        cls.panda = JointRecorder("/panda/joint_states")
        cls.iiwa = JointRecorder("/iiwa/joint_states")
        cls.panda_arm = rospy.Publisher("/panda/arm_controller/command", JointTrajectory, queue_size=10)
        cls.panda_hand = rospy.Publisher("/panda/hand_controller/command", Float64MultiArray, queue_size=10)
        cls.iiwa_arm = rospy.Publisher("/iiwa/arm_controller/command", JointTrajectory, queue_size=10)
        cls.tf_buffer = tf2_ros.Buffer(cache_time=rospy.Duration(30.0))
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        for publisher in (cls.panda_arm, cls.panda_hand, cls.iiwa_arm):
            wait_for(lambda: publisher.get_num_connections() > 0, 60.0, f"a subscriber on {publisher.resolved_name}")
        wait_for(lambda: cls.panda.latest() and cls.iiwa.latest(), 60.0, "joint_states of the Panda and the iiwa")

    def test_0_husky_scan_hz(self):
        self.assertEqual(self.rates["scan"].failure(), "")

    def test_0_panda_joint_states_hz(self):
        self.assertEqual(self.rates["panda_joint_states"].failure(), "")

    def track(self, recorder, publisher, joints, points, tolerance, what):
        """Send a trajectory that starts 0.5 s of sim time from now; check each point at its time."""
        start = recorder.latest()[0] + 0.5
        publisher.publish(trajectory(joints, points, start))
        for positions, t in points:
            sample = wait_for(lambda: recorder.at(start + t), 30.0, f"{what}: joint_states at t = {t} s")
            stamp, measured = sample
            errors = [abs(measured[name] - target) for name, target in zip(joints, positions)]
            self.assertLess(max(errors), tolerance,
                            f"{what}: at {stamp - start:.3f} s after the start, joint errors {np.round(errors, 4)} "
                            f"against the point due at {t} s (tolerance {tolerance} rad)")

    def test_panda_arm_reaches_trajectory_points_on_time(self):
        first = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]
        second = [-0.2, 0.1, -0.1, -1.6, -0.2, 2.0, 0.9]
        # 0.02 rad: the position controller follows the spline's desired state with bullet's position motor,
        # which lags a moving target by about 0.005 rad here (test/unit/test_sim_controllers.py)
        self.track(self.panda, self.panda_arm, PANDA_ARM, [(first, 1.5), (second, 3.0)], 0.02, "panda arm")

    def test_panda_fingers_follow_group_command(self):
        self.panda_hand.publish(Float64MultiArray(data=[0.03, 0.03]))
        wait_for(lambda: all(abs(self.panda.latest()[1][f"panda_finger_joint{i}"] - 0.03) < 0.002 for i in (1, 2)),
                 20.0, "both Panda fingers at 0.03 m")

    def test_iiwa_effort_control_reaches_goal(self):
        goal = [0.4, 0.5, -0.3, -1.0, 0.2, 0.6, -0.4]
        # PID over effort lags more than a position motor: 0.05 rad at the point's time
        self.track(self.iiwa, self.iiwa_arm, IIWA_ARM, [(goal, 2.0)], 0.05, "iiwa arm")
        start = self.iiwa.latest()[0]
        settled = wait_for(lambda: self.iiwa.at(start + 1.0), 20.0, "iiwa settled 1 s after its goal")[1]
        errors = [abs(settled[n] - g) for n, g in zip(IIWA_ARM, goal)]
        self.assertLess(max(errors), 0.01, f"iiwa 1 s after the goal: errors {np.round(errors, 4)}")

    def test_husky_laser_sees_obstacles_at_known_distances(self):
        scan = rospy.wait_for_message("/husky/scan", LaserScan, timeout=20.0)
        state = self.link_state("husky::base_link", "")
        self.assertTrue(state.success, state.status_message)
        p = state.link_state.pose.position
        q = state.link_state.pose.orientation
        yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
        x, y = p.x, p.y  # the laser sits straight above base_link (xyz 0, 0, 0.35)
        expected = {  # world direction of the ray -> distance to the obstacle's surface
            0.0: 3.0 - x,                                                  # the wall's face at x = 3.0
            math.pi / 2: (HUSKY_Y + 2.15 - y) - math.sqrt(0.15 ** 2 - x ** 2),  # the post, centre (0, 8.15)
            math.pi: x - (-2.5),                                           # the crate's face at x = -2.5
        }
        self.assertLess(abs(x), 0.05, f"the Husky moved: x = {x}")
        for direction, distance in expected.items():
            angle = math.remainder(direction - yaw, 2 * math.pi)
            index = int(round((angle - scan.angle_min) / scan.angle_increment)) % len(scan.ranges)
            measured = scan.ranges[index]
            ray_angle = scan.angle_min + index * scan.angle_increment
            # the ray at that index points a little off the exact direction: correct a flat face's distance
            off = math.remainder(ray_angle - angle, 2 * math.pi)
            self.assertLess(abs(measured * math.cos(off) - distance), 0.02,
                            f"ray {index} ({math.degrees(ray_angle):.1f} deg): {measured:.3f} m, "
                            f"expected {distance:.3f} m")
        misses = [r for r in scan.ranges if math.isinf(r)]
        self.assertTrue(misses, "every ray hit something: the open directions should miss (inf)")

    def test_husky_imu_at_rest_reads_gravity(self):
        imu = rospy.wait_for_message("/husky/imu/data", Imu, timeout=20.0)
        a, w = imu.linear_acceleration, imu.angular_velocity
        self.assertAlmostEqual(math.sqrt(a.x ** 2 + a.y ** 2 + a.z ** 2), 9.81, delta=0.1)
        self.assertGreater(a.z, 9.6, f"gravity's reaction along the IMU's z (up): {a}")
        self.assertLess(max(abs(w.x), abs(w.y), abs(w.z)), 0.05, f"angular velocity at rest: {w}")
        self.assertEqual(imu.header.frame_id, "imu_link")

    def test_husky_bumper_reports_wheels_on_ground(self):
        contacts = rospy.wait_for_message("/husky/bumper", ContactsState, timeout=20.0)
        touching = {(s.collision1_name, s.collision2_name) for s in contacts.states}
        self.assertTrue(any(other.startswith("ground_plane::") for _, other in touching), f"contacts: {touching}")

    def test_zz_husky_drives_through_diff_drive(self):
        # last (unittest runs tests by name): it moves the Husky, which the laser and IMU checks need at rest
        odom = []
        rospy.Subscriber("/husky/husky_velocity_controller/odom", Odometry, odom.append, queue_size=100)
        cmd = rospy.Publisher("/husky/husky_velocity_controller/cmd_vel", Twist, queue_size=10)
        wait_for(lambda: cmd.get_num_connections() > 0 and odom, 20.0, "the diff drive's cmd_vel and odom")
        x0 = odom[-1].pose.pose.position.x
        twist = Twist()
        twist.linear.x = -0.3  # backwards, away from the wall; the crate is 2.5 m behind

        def moved():
            cmd.publish(twist)
            return odom[-1].pose.pose.position.x < x0 - 0.2

        wait_for(moved, 20.0, "the Husky's odometry 0.2 m back from its start", period=0.1)
        state = self.link_state("husky::base_footprint", "")
        self.assertLess(state.link_state.pose.position.x, 0.05 - 0.15, "ground truth: the Husky went back")

    def test_scene_camera_sees_red_cube(self):
        image = rospy.wait_for_message("/sim/scene_camera/image_raw", Image, timeout=20.0)
        pixels = np.frombuffer(image.data, np.uint8).reshape(image.height, image.width, 3).astype(int)
        centre = pixels[image.height // 2 - 2:image.height // 2 + 2, image.width // 2 - 2:image.width // 2 + 2]
        # the cube's face is lit from above at a slant: a dark red (about 137, 7, 7), red-dominated
        red = (centre[..., 0] > 80) & (centre[..., 0] > 4 * centre[..., 1]) & (centre[..., 0] > 4 * centre[..., 2])
        self.assertGreater(red.mean(), 0.9, f"centre pixels of the scene camera: {centre.reshape(-1, 3)[:4]}")
        depth = rospy.wait_for_message("/sim/scene_camera/depth/image_raw", Image, timeout=20.0)
        values = np.frombuffer(depth.data, np.float32).reshape(depth.height, depth.width)
        # the camera at x = 2.0 looks along -x; the cube's face is at x = 0.63 (if the cube has not been touched)
        self.assertAlmostEqual(float(values[depth.height // 2, depth.width // 2]), 2.0 - 0.63, delta=0.03)

    def test_trajectory_state_topic(self):
        state = rospy.wait_for_message("/panda/arm_controller/state", JointTrajectoryControllerState, timeout=20.0)
        self.assertEqual(list(state.joint_names), PANDA_ARM)
        self.assertEqual(len(state.actual.positions), 7)

    def test_every_link_is_in_tf(self):
        for namespace, root_frame in (("panda", "world"), ("iiwa", "world"), ("husky", "odom")):
            description = RobotDescription.from_text(rospy.get_param(f"/{namespace}/robot_description"), namespace)
            for link in description.links:
                ok = wait_for(lambda: self.tf_buffer.can_transform(root_frame, link, rospy.Time(0)), 20.0,
                              f"tf {root_frame} -> {link} ({namespace})")
                self.assertTrue(ok)


if __name__ == "__main__":
    rostest.rosrun(PKG, "robot_world_checks", RobotWorldChecks, sys.argv)

# The thesis's Husky (the VDP and RL studies' world, until now the HuskyWorld class) as ros_control
# controllers: husky_controllers.yaml's diff drive with what the studies' figures were made with:
#  - no acceleration limits: the studies respawn the Husky every few periods and steer it hard from the first
#    (husky_control limits 3 m/s^2 and 6 rad/s^2, which would stretch every start over 17 periods);
#  - a Twist holds until the next one (HuskyWorld's cmd_timeout 0 = never; ros_control has no "never", so a
#    timeout of 11 days);
#  - the geometry of pybullet_data's husky.urdf written out, as HuskyConfig had it;
#  - no odom tf from the wheels: the thesis's odom frame is the ground truth's.
# Load it with husky_urdf_overrides.yaml (the chassis' centre of mass, the wheels' torque) and
# husky_ground_truth.yaml (the odometry the studies read): launch/husky_world.launch, docs/worlds.md.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

husky_velocity_controller:
  type: diff_drive_controller/DiffDriveController
  left_wheel: [front_left_wheel, rear_left_wheel]
  right_wheel: [front_right_wheel, rear_right_wheel]
  publish_rate: 50
  pose_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 0.03]
  twist_covariance_diagonal: [0.001, 0.001, 0.001, 1000000.0, 1000000.0, 0.03]
  cmd_vel_timeout: 1000000.0
  base_frame_id: base_footprint
  enable_odom_tf: false       # odom -> base_footprint is the ground truth's (husky_ground_truth.yaml)
  wheel_separation: 0.5708
  wheel_radius: 0.17775
  wheel_separation_multiplier: 1.808
  wheel_radius_multiplier: 0.9888
  linear:
    x: {has_velocity_limits: true, max_velocity: 1.0}
  angular:
    z: {has_velocity_limits: true, max_velocity: 2.0}
  bullet:
    contact_friction: {mu: 1.0, slip_velocity: 0.05}

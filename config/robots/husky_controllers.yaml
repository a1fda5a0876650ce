# ros_control controllers of the Clearpath Husky (pybullet_data husky/husky.urdf), after husky_control's
# control.yaml: the same controller names, wheels and covariances. Two things differ, and why:
#  - base_frame_id: base_footprint, the root link of pybullet_data's husky.urdf (Clearpath's current
#    husky_description has base_link as root);
#  - the multipliers and bullet/contact_friction: bullet's own wheel friction makes a skid-steer robot
#    stick-slip in turns (docs/worlds.md), so the diff drive computes the wheels' contact friction itself, and
#    the multipliers are the calibrated ones of `make husky-tracking` (husky_control: 1.875 and 1.0).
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
  cmd_vel_timeout: 0.25
  base_frame_id: base_footprint
  enable_odom_tf: true
  wheel_separation_multiplier: 1.808
  wheel_radius_multiplier: 0.9888
  linear:
    x:
      has_velocity_limits: true
      max_velocity: 1.0
      has_acceleration_limits: true
      max_acceleration: 3.0
  angular:
    z:
      has_velocity_limits: true
      max_velocity: 2.0
      has_acceleration_limits: true
      max_acceleration: 6.0
  bullet:
    contact_friction: {mu: 1.0, slip_velocity: 0.05}

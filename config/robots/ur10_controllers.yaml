# The thesis's UR10 (src/tf_node/sim/urdf/ur10.urdf, ur_description's names) under ros_control, as
# ur_gazebo's arm_controller.yaml configures it: a position JointTrajectoryController on the six joints.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

arm_controller:
  type: position_controllers/JointTrajectoryController
  joints: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint, wrist_1_joint, wrist_2_joint, wrist_3_joint]
  constraints:
    goal_time: 0.6
    stopped_velocity_tolerance: 0.05
  stop_trajectory_duration: 0.5
  state_publish_rate: 25

# ros_control controllers of the Franka Panda (pybullet_data franka_panda/panda.urdf), the file a Gazebo user
# loads before `controller_manager spawner`: robot_world.launch loads it into the robot's namespace.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

# The 7 arm joints follow trajectory_msgs/JointTrajectory on arm_controller/command.
arm_controller:
  type: position_controllers/JointTrajectoryController
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  constraints:
    goal_time: 0.5
    stopped_velocity_tolerance: 0.05
    panda_joint1: {trajectory: 0.3, goal: 0.02}
    panda_joint2: {trajectory: 0.3, goal: 0.02}
    panda_joint3: {trajectory: 0.3, goal: 0.02}
    panda_joint4: {trajectory: 0.3, goal: 0.02}
    panda_joint5: {trajectory: 0.3, goal: 0.02}
    panda_joint6: {trajectory: 0.3, goal: 0.02}
    panda_joint7: {trajectory: 0.3, goal: 0.02}
  stop_trajectory_duration: 0.2
  state_publish_rate: 25

# The two fingers on hand_controller/command (std_msgs/Float64MultiArray, metres each).
hand_controller:
  type: position_controllers/JointGroupPositionController
  joints: [panda_finger_joint1, panda_finger_joint2]

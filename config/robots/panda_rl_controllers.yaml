# The Panda's controllers for the reaching study: the same types as config/robots/panda_controllers.yaml, with
# no path and goal tolerances (every 0.1 s a new one-point trajectory replaces the last, so a goal is never
# held long enough to check) and joint states at the study's 10 Hz control rate.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 10

arm_controller:
  type: position_controllers/JointTrajectoryController
  joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
  state_publish_rate: 10

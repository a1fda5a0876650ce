# ros_control controllers of the KUKA LBR iiwa (pybullet_data kuka_iiwa/model.urdf) under effort control: the
# trajectory controller closes a PID loop per joint and commands torques, as effort_controllers do on a real
# iiwa or in Gazebo. The URDF's joint damping (0.5 N m s/rad) is applied by the simulation.
joint_state_controller:
  type: joint_state_controller/JointStateController
  publish_rate: 50

arm_controller:
  type: effort_controllers/JointTrajectoryController
  joints: [lbr_iiwa_joint_1, lbr_iiwa_joint_2, lbr_iiwa_joint_3, lbr_iiwa_joint_4, lbr_iiwa_joint_5,
           lbr_iiwa_joint_6, lbr_iiwa_joint_7]
  gains:   # tuned in bullet at a 1 ms physics step (config/worlds/iiwa.yaml): at 4 ms its light wrist links go
           # unstable under these gains (test/unit/test_sim_controllers.py tracks with them)
    lbr_iiwa_joint_1: {p: 1000.0, i: 2000.0, d: 50.0, i_clamp: 100.0}
    lbr_iiwa_joint_2: {p: 1000.0, i: 2000.0, d: 50.0, i_clamp: 100.0}
    lbr_iiwa_joint_3: {p: 500.0, i: 1000.0, d: 20.0, i_clamp: 50.0}
    lbr_iiwa_joint_4: {p: 500.0, i: 1000.0, d: 20.0, i_clamp: 50.0}
    lbr_iiwa_joint_5: {p: 100.0, i: 200.0, d: 4.0, i_clamp: 10.0}
    lbr_iiwa_joint_6: {p: 50.0, i: 100.0, d: 2.0, i_clamp: 5.0}
    lbr_iiwa_joint_7: {p: 20.0, i: 40.0, d: 0.4, i_clamp: 2.0}
  constraints:
    goal_time: 1.0
    stopped_velocity_tolerance: 0.05
  state_publish_rate: 25

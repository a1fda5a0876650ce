# The RL study's Husky world (case study 3, launch/rl_husky_world.launch and tf_node.envs.husky_goal): a ground
# plane, 4 ms physics, one control period of 0.1 s per action (HuskyGoalParams.control_period).
time_step: 0.004
control_period_steps: 25

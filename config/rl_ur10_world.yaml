# UR10 world of the RL study (case study 3): lockstep and fast, a control period of 0.1 s (25 physics steps
# of 4 ms), no camera (the task sees joint states), as tf_node.envs.ur10_reach.ur10_rl_world_config builds it
# for the gymnasium face. Keys: tf_node.sim.config.WorldConfig.
world: ur10
time_step: 0.004
control_period_steps: 25     # 0.1 s per action (Ur10ReachParams.control_period)
publish_rate: 10.0
seed: 0
gravity: -9.81
mode: lockstep
fast: true
lockstep_timeout: 0.0
lockstep_resend_s: 0.0       # an actor may wait up to learners.max_wait_s for the learners: no second copy of a state meanwhile
publish_clock: false
frame_prefix: ""
robot_model: ur10
ur10:
  camera:
    rate: 0.0                # off

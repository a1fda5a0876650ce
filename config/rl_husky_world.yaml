# Husky world of the RL study (case study 3): lockstep and fast, a control period of 0.1 s (25 physics
# steps of 4 ms), as tf_node.envs.husky_goal.husky_rl_world_config builds it for the gymnasium face.
# Keys: tf_node.sim.config.WorldConfig; launch/rl_husky.launch starts one per actor namespace.
world: husky
time_step: 0.004
control_period_steps: 25     # 0.1 s per action (HuskyGoalParams.control_period)
publish_rate: 10.0
seed: 0
gravity: -9.81
mode: lockstep               # one control period per action: the world waits for tf_node
fast: true                   # no wall-clock pacing
lockstep_timeout: 0.0
lockstep_resend_s: 0.0       # an actor may wait up to learners.max_wait_s for the learners: no second copy of a state meanwhile
paused: false
publish_clock: false         # m worlds under one master: none of them owns /clock
frame_prefix: ""
robot_model: husky

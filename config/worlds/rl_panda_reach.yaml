# The Panda reaching study's world (launch/rl_panda_reach_world.launch, tf_node.envs.panda_reach): a control
# period of 0.1 s (25 physics steps of 4 ms), the Panda at the origin, a visual-only goal marker.
time_step: 0.004
control_period_steps: 25     # 0.1 s per action (PandaReachParams.control_period)
objects:
  - {name: goal, type: sphere, radius: 0.03, collision: false, position: [0.5, 0.0, 0.35], color: [0.1, 0.8, 0.2, 1.0]}

# The RL study's UR10 world (case study 3, launch/rl_ur10_world.launch and tf_node.envs.ur10_reach): the
# reaching scene's table and sphere, no camera (the task sees joint states), one control period of 0.1 s per
# action (Ur10ReachParams.control_period).
time_step: 0.004
control_period_steps: 25
objects:
  - {name: table, type: urdf, file: ../../src/tf_node/sim/urdf/table.urdf, position: [0.7, 0.0, 0.0], fixed_base: true}  # top at z = 0.15
  - {name: sphere, type: sphere, radius: 0.04, position: [0.7, 0.0, 0.45], color: [0.9, 0.1, 0.1, 1.0], collision: false}

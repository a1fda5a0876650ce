# UR10 world of the bullet robot node (scripts/bullet_sim), loaded into its private parameters by
# launch/ur10_world.launch. Keys are the fields of tf_node.sim.config.WorldConfig (unknown keys are errors).
# The launch args gui, mode, fast, seed override the same keys here.
world: ur10                  # world kind: husky | ur10
time_step: 0.004             # physics step, s
control_period_steps: 5      # physics steps per control period (20 ms: 50 Hz control; one lockstep advance)
publish_rate: 50.0           # joint_states, tf, sphere_pose in Hz (real-time mode)
seed: 0                      # the one seed (also draws the sphere when ur10.sphere_position is null)
gravity: -9.81
mode: realtime               # realtime | lockstep
fast: false
lockstep_timeout: 0.0
publish_clock: true
frame_prefix: ""
robot_model: ur10
models:
  - {name: ground_plane, urdf: plane.urdf, fixed_base: true}
  - {name: ur10, urdf: ur10.urdf, position: [0.0, 0.0, 0.0], fixed_base: true}      # src/tf_node/sim/urdf
  - {name: table, urdf: table.urdf, position: [0.7, 0.0, 0.0], fixed_base: true}    # top at z = 0.15
  - {name: sphere, urdf: sphere.urdf, position: [0.7, 0.0, 0.45], fixed_base: true} # visual-only target
ur10:
  workspace_centre: [0.7, 0.0, 0.45]   # cuboid where spheres go: x 0.45..0.95, y -0.5..0.5, z 0.2..0.7
  workspace_size: [0.5, 1.0, 0.5]
  sphere_model: sphere
  sphere_position: [0.7, 0.0, 0.45]    # null: drawn in the cuboid from the seed on start and every reset
  home_positions: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]   # rad, shoulder_pan .. wrist_3
  position_gain: 0.3                   # pybullet POSITION_CONTROL gains
  velocity_gain: 1.0
  max_forces: [330.0, 330.0, 150.0, 54.0, 54.0, 54.0]             # N m
  camera:
    width: 64
    height: 64
    fov_deg: 60.0                      # vertical
    eye: [1.95, 0.0, 1.15]             # world frame, m
    target: [0.7, 0.0, 0.45]           # the cuboid centre
    up: [0.0, 0.0, 1.0]
    near: 0.05
    far: 5.0
    rate: 10.0                         # image + camera_info Hz (real-time mode)

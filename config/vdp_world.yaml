# Husky world of the VDP study (copy of husky_world.yaml, lockstep and fast). Keys: tf_node.sim.config.WorldConfig.
# The launch args mode, fast, seed, lockstep_timeout, paused override the same keys here.
world: husky                 # world kind: husky | ur10
time_step: 0.004             # physics step, s
control_period_steps: 5      # physics steps per control period (20 ms: 50 Hz control; one lockstep advance)
publish_rate: 50.0           # odom, joint_states, tf in Hz (real-time mode; lockstep publishes every period)
seed: 0                      # the one seed
gravity: -9.81               # m/s^2 along world z
mode: lockstep               # the study runs lockstep: a seed repeats a run
fast: true                   # no wall-clock pacing
lockstep_timeout: 0.0        # never advance without an answer (the launch arg lockstep_timeout overrides it: 0.5 by hand)
lockstep_resend_s: 0.0       # never publish a state twice either: a run repeats bit for bit even on a machine so loaded that tf_node takes over a second
paused: false                # the study launches paused:=true and unpauses once tf_node and the relay are connected
publish_clock: true          # publish /clock (one world per ROS master)
frame_prefix: ""             # prefix of every tf frame id
robot_model: husky           # the robot among the models
models:                      # loaded at start and on reset_world
  - {name: ground_plane, urdf: plane.urdf, fixed_base: true}
  - {name: husky, urdf: husky/husky.urdf, position: [0.0, 0.0, 0.02], rpy: [0.0, 0.0, 0.0]}
husky:
  wheel_radius: 0.17775               # m (husky.urdf)
  wheel_radius_multiplier: 0.9888     # effective rolling radius / wheel_radius (calibrated, docs/worlds.md)
  wheel_separation: 0.5708            # m between left and right wheels (husky.urdf)
  wheel_separation_multiplier: 1.808  # skid-steer effective track / separation (calibrated, docs/worlds.md)
  max_linear_speed: 1.0               # m/s, |linear.x| clamped
  max_angular_speed: 2.0              # rad/s, |angular.z| clamped
  max_wheel_torque: 100.0             # N m per wheel
  wheel_friction: 1.0                 # Coulomb coefficient wheel-ground, every direction (husky.urdf)
  slip_velocity: 0.05                 # m/s: friction grows with slip below this (regularised Coulomb)
  chassis_com: [-0.00065, -0.00085, 0.09947]  # base_link centre of mass, m (x: Clearpath's husky_description)
  cmd_timeout: 0.0                    # sim s after the last Twist when the wheels stop; 0 = never

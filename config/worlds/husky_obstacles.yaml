# Obstacles for the Husky (launch/husky_laser_world.launch; its laser, IMU and bumper are in
# config/robots/husky_sensors.yaml and come with the robot).
# The obstacles' near faces are at known distances from the origin, where the Husky starts:
#   wall   x = +3.0 m (its face towards the robot), post  y = +2.0 m (nearest point), crate x = -2.5 m.
time_step: 0.004
control_period_steps: 5
objects:
  - {name: wall, type: box, size: [0.2, 3.0, 1.0], position: [3.1, 0.0, 0.5], color: [0.7, 0.7, 0.7, 1.0]}
  - {name: post, type: cylinder, radius: 0.15, length: 1.0, position: [0.0, 2.15, 0.5], color: [0.2, 0.4, 0.8, 1.0]}
  - {name: crate, type: box, size: [0.4, 0.4, 1.0], position: [-2.7, 0.0, 0.5], color: [0.6, 0.4, 0.2, 1.0]}

# One world for robot_world.test: the Panda at the origin beside a table and a red cube that a scene camera
# sees, the iiwa at y = -2 m, the Husky at y = 6 m among obstacles at known distances from its start:
#   wall face x = +3.0 m, post nearest point y = 6 + 2.0 m, crate face x = -2.5 m.
time_step: 0.001         # the iiwa's effort gains need 1 ms (config/worlds/iiwa.yaml)
control_period_steps: 20
objects:
  - {name: table, type: box, size: [0.6, 0.8, 0.4], position: [0.65, 0.0, 0.2], color: [0.8, 0.7, 0.5, 1.0]}
  - {name: red_cube, type: box, size: [0.06, 0.06, 0.06], mass: 0.1, position: [0.6, 0.0, 0.43],
     color: [0.9, 0.05, 0.05, 1.0]}
  - {name: wall, type: box, size: [0.2, 3.0, 1.0], position: [3.1, 6.0, 0.5]}
  - {name: post, type: cylinder, radius: 0.15, length: 1.0, position: [0.0, 8.15, 0.5]}
  - {name: crate, type: box, size: [0.4, 0.4, 1.0], position: [-2.7, 6.0, 0.5]}
sensors:
  - name: scene_camera
    type: depth_camera
    xyz: [2.0, 0.0, 0.43]
    rpy: [0.0, 0.0, 3.14159265]
    update_rate: 10
    cameraName: scene_camera
    frameName: scene_camera_optical
    horizontal_fov: 0.3   # narrow: the 6 cm cube 1.37 m away fills about 9 of the 64 columns
    image: {width: 64, height: 48}
    clip: {near: 0.05, far: 5.0}

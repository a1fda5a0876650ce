# The Franka Panda beside a table with a red cube, and a camera that looks at both (robot_world.launch world:=...).
time_step: 0.004
control_period_steps: 5
objects:
  - {name: table, type: box, size: [0.6, 0.8, 0.4], position: [0.65, 0.0, 0.2], color: [0.8, 0.7, 0.5, 1.0]}
  - {name: red_cube, type: box, size: [0.06, 0.06, 0.06], mass: 0.1, position: [0.6, 0.0, 0.43],
     color: [0.9, 0.05, 0.05, 1.0], friction: 1.0}
sensors:
  # A camera fixed in the world (no model), 1.4 m in front of the cube, looking back at it along -x.
  # gazebo_ros_camera's names: cameraName, imageTopicName, frameName, horizontal_fov, image, clip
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

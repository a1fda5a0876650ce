# The reaching study's scene (launch/ur10_world.launch, tf_node.sim.thesis_ur10): the table under the
# workspace, the red target sphere, its pose topic, and the workspace camera at eye (1.95, 0, 1.15) looking at
# the workspace centre (0.7, 0, 0.45): yaw pi, pitch atan2(0.7, 1.25) = 0.5105 rad down, 60 degrees of view.
time_step: 0.004
control_period_steps: 5        # 20 ms: 50 Hz control
objects:
  - {name: table, type: urdf, file: ../../src/tf_node/sim/urdf/table.urdf, position: [0.7, 0.0, 0.0], fixed_base: true}  # top at z = 0.15
  # visual only: a marker the arm reaches into without pushing it (the task's goal, not an obstacle)
  - {name: sphere, type: sphere, radius: 0.04, position: [0.7, 0.0, 0.45], color: [0.9, 0.1, 0.1, 1.0], collision: false}
sensors:
  - name: camera
    type: depth_camera
    xyz: [1.95, 0.0, 1.15]
    rpy: [0.0, 0.5105, 3.14159265]
    update_rate: 10
    cameraName: camera
    frameName: camera_optical_frame
    horizontal_fov: 1.0472
    image: {width: 64, height: 64}
    clip: {near: 0.05, far: 5.0}
  # the sphere's pose (geometry_msgs/PoseStamped in world) and the tf world -> sphere, for rviz and the page
  - {name: sphere_pose, type: pose, model: sphere, topicName: sphere_pose, update_rate: 50, publish_tf: true}

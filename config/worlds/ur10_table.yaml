# The reaching study's scene as a world file: the table under the workspace, the target sphere (visual only in
# the thesis's world; here a small static body), and the workspace camera at eye (1.95, 0, 1.15) looking at the
# workspace centre (0.7, 0, 0.45): yaw pi, pitch atan2(0.7, 1.25) = 0.5105 rad down, 60 degrees of view.
time_step: 0.004
control_period_steps: 5
objects:
  - {name: table, type: urdf, file: ../../src/tf_node/sim/urdf/table.urdf, position: [0.7, 0.0, 0.0], fixed_base: true}  # top at z = 0.15
  - {name: sphere, type: sphere, radius: 0.04, position: [0.7, 0.0, 0.45], color: [0.9, 0.1, 0.1, 1.0]}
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

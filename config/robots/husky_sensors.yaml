# The Husky's own sensors (robot_world.launch sensors:=...): they come with it into any world, shared or not,
# as the sensor plugins of a Gazebo robot's URDF do. Entries as in a world file's sensors:, model = this robot.
sensors:
  - name: front_laser
    type: laser
    link: base_link
    xyz: [0.0, 0.0, 0.35]
    update_rate: 10
    samples: 360
    min_angle: -3.14159265
    max_angle: 3.14159265
    range: {min: 0.3, max: 10.0}
    noise: {mean: 0.0, stddev: 0.003}
    topicName: scan
    frameName: laser
  - name: imu
    type: imu
    link: base_link
    xyz: [0.0, 0.0, 0.1]
    update_rate: 50
    gaussianNoise: 0.001
    topicName: imu/data
    frameName: imu_link
  - name: bumper
    type: contact
    link: base_link
    all_links: true
    update_rate: 10
    bumperTopicName: bumper
    frameName: base_link

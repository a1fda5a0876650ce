# The thesis's Husky odometry (robot_world.launch sensors:=...): ground truth of base_footprint (the URDF's
# root, base_link's x, y and yaw), as Gazebo's p3d plugin gives it, on `odom` in the robot's namespace, the
# world frame named odom (the thesis's odom is the world), and as the tf odom -> base_footprint, under
# robot_state_publisher's tree. Its twist is in base_footprint (nav_msgs/Odometry's child frame) and the mean
# over the last control period: what the Husky did over the period a controller acts once in (docs/worlds.md,
# p3d). The diff drive's own wheel odometry stays on husky_velocity_controller/odom, without its tf.
sensors:
  - name: ground_truth
    type: p3d
    link: base_footprint
    update_rate: 0              # every control period: the mean is over exactly one
    topicName: odom
    frameName: odom
    publish_tf: true
    twist_frame: body
    twist_mean: true

# The thesis's Husky odometry (robot_world.launch sensors:=...): ground truth of base_link, as Gazebo's p3d
# plugin gives it, on `odom` in the robot's namespace, in the world frame. Its twist is in base_link
# (nav_msgs/Odometry's child frame) and the mean over the last control period: what the Husky did over the
# period a controller acts once in (docs/worlds.md, p3d). The diff drive's own wheel odometry stays on
# husky_velocity_controller/odom, with its odom -> base_footprint tf, as under Gazebo.
sensors:
  - name: ground_truth
    type: p3d
    link: base_link
    update_rate: 50
    topicName: odom
    frameName: world
    twist_frame: body
    twist_mean: true

<launch>
  <!-- The Husky of pybullet_data among obstacles, with a 360-ray laser (scan), an IMU (imu/data) and a bumper,
       driven by husky_control's diff drive on husky_velocity_controller/cmd_vel. -->
  <arg name="namespace" default="husky"/>
  <arg name="mode" default="realtime"/>
  <arg name="fast" default="false"/>
  <arg name="gui" default="false"/>
  <arg name="seed" default="0"/>
  <arg name="world_name" default=""/>
  <arg name="world_role" default="auto"/>
  <arg name="publish_clock" default="true"/>
  <include file="$(find tf_node)/launch/robot_world.launch">
    <arg name="urdf" value="husky/husky.urdf"/>
    <arg name="controllers" value="$(find tf_node)/config/robots/husky_controllers.yaml"/>
    <arg name="spawn" value="joint_state_controller husky_velocity_controller"/>
    <arg name="sensors" value="$(find tf_node)/config/robots/husky_sensors.yaml"/>
    <arg name="world" value="$(find tf_node)/config/worlds/husky_obstacles.yaml"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="model" value="husky"/>
    <arg name="z" value="0.02"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="fast" value="$(arg fast)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="world_name" value="$(arg world_name)"/>
    <arg name="world_role" value="$(arg world_role)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
  </include>
</launch>

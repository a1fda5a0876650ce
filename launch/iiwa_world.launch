<launch>
  <!-- The KUKA LBR iiwa of pybullet_data under effort control: arm_controller is an
       effort_controllers/JointTrajectoryController with PID gains (config/robots/iiwa_controllers.yaml). -->
  <arg name="namespace" default="iiwa"/>
  <arg name="world" default="$(find tf_node)/config/worlds/iiwa.yaml" doc="the world YAML (a 1 ms physics step)"/>
  <arg name="mode" default="realtime"/>
  <arg name="fast" default="false"/>
  <arg name="gui" default="false"/>
  <arg name="world_name" default=""/>
  <arg name="world_role" default="auto"/>
  <arg name="x" default="0.0"/>
  <arg name="y" default="0.0"/>
  <arg name="publish_clock" default="true"/>
  <include file="$(find tf_node)/launch/robot_world.launch">
    <arg name="urdf" value="kuka_iiwa/model.urdf"/>
    <arg name="controllers" value="$(find tf_node)/config/robots/iiwa_controllers.yaml"/>
    <arg name="spawn" value="joint_state_controller arm_controller"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="model" value="iiwa"/>
    <arg name="fixed_base" value="true"/>
    <arg name="x" value="$(arg x)"/>
    <arg name="y" value="$(arg y)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="fast" value="$(arg fast)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="world_name" value="$(arg world_name)"/>
    <arg name="world_role" value="$(arg world_role)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
  </include>
</launch>

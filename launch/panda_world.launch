<launch>
  <!-- The Franka Panda of pybullet_data beside a table and a red cube: arm_controller (position
       JointTrajectoryController, 7 joints), hand_controller (JointGroupPositionController, 2 fingers),
       joint_state_controller; a depth camera on the scene. docs/worlds.md, "Bring your own robot". -->
  <arg name="namespace" default="panda"/>
  <arg name="world" default="$(find tf_node)/config/worlds/panda_table.yaml" doc="the world YAML"/>
  <arg name="mode" default="realtime"/>
  <arg name="fast" default="false"/>
  <arg name="gui" default="false"/>
  <arg name="seed" default="0"/>
  <arg name="world_name" default=""/>
  <arg name="world_role" default="auto"/>
  <arg name="publish_clock" default="true"/>
  <include file="$(find tf_node)/launch/robot_world.launch">
    <arg name="urdf" value="franka_panda/panda.urdf"/>
    <arg name="controllers" value="$(find tf_node)/config/robots/panda_controllers.yaml"/>
    <arg name="spawn" value="joint_state_controller arm_controller hand_controller"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="model" value="panda"/>
    <arg name="fixed_base" value="true"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="fast" value="$(arg fast)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="world_name" value="$(arg world_name)"/>
    <arg name="world_role" value="$(arg world_role)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
  </include>
</launch>

<launch>
  <!-- The thesis's Husky in the generic bullet world, as configuration only (docs/worlds.md): pybullet_data's
       husky.urdf with its corrections (config/robots/husky_urdf_overrides.yaml), the studies' diff drive
       (husky_thesis_controllers.yaml) and a p3d ground truth on `odom` (husky_ground_truth.yaml). The diff drive
       listens on `cmd_vel` in the namespace (the thesis's topic; husky_control's husky_velocity_controller/cmd_vel
       is remapped to it), its wheel odometry stays on husky_velocity_controller/odom. -->
  <arg name="world" default="$(find tf_node)/config/worlds/empty.yaml" doc="world YAML of the generic world (config/worlds/)"/>
  <arg name="cmd_vel" default="cmd_vel" doc="the Twist topic the Husky follows (a relay between tf_node and the world: cmd_vel_applied)"/>
  <arg name="gui" default="false" doc="open the pybullet GUI"/>
  <arg name="mode" default="realtime" doc="realtime | lockstep"/>
  <arg name="fast" default="false" doc="no pacing to the wall clock"/>
  <arg name="seed" default="0" doc="the world's one seed"/>
  <arg name="namespace" default="/" doc="namespace of the node's topics and services"/>
  <arg name="publish_clock" default="true" doc="publish /clock (one world per master)"/>
  <arg name="lockstep_timeout" default="0.0" doc="lockstep: seconds to wait for a command; 0 = forever"/>
  <arg name="lockstep_resend_s" default="1.0" doc="lockstep: publish an unanswered state again after this many wall seconds; 0 = never"/>
  <arg name="frame_prefix" default="" doc="prefix of the tf frame ids (e.g. robot0/ for a second world)"/>
  <arg name="paused" default="false" doc="start paused (gazebo's paused:=true); lockstep publishes its first observation on unpause_physics"/>
  <arg name="use_sim_time" default="true" doc="set /use_sim_time so that other nodes follow /clock"/>
  <arg name="respawn" default="false" doc="roslaunch starts the world again when it dies (then it is not required)"/>
  <arg name="robot_state_publisher" default="true" doc="start Debian's robot_state_publisher for the links' tf"/>

  <group>
    <remap from="husky_velocity_controller/cmd_vel" to="$(arg cmd_vel)"/>
    <include file="$(find tf_node)/launch/robot_world.launch">
      <arg name="urdf" value="husky/husky.urdf"/>
      <arg name="controllers" value="$(find tf_node)/config/robots/husky_thesis_controllers.yaml"/>
      <arg name="urdf_overrides" value="$(find tf_node)/config/robots/husky_urdf_overrides.yaml"/>
      <arg name="sensors" value="$(find tf_node)/config/robots/husky_ground_truth.yaml"/>
      <arg name="spawn" value="joint_state_controller husky_velocity_controller"/>
      <arg name="world" value="$(arg world)"/>
      <arg name="namespace" value="$(arg namespace)"/>
      <arg name="model" value="husky"/>
      <arg name="node_name" value="bullet_sim"/>
      <arg name="z" value="0.02"/>
      <arg name="gui" value="$(arg gui)"/>
      <arg name="mode" value="$(arg mode)"/>
      <arg name="fast" value="$(arg fast)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="paused" value="$(arg paused)"/>
      <arg name="publish_clock" value="$(arg publish_clock)"/>
      <arg name="use_sim_time" value="$(arg use_sim_time)"/>
      <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
      <arg name="lockstep_resend_s" value="$(arg lockstep_resend_s)"/>
      <arg name="frame_prefix" value="$(arg frame_prefix)"/>
      <arg name="respawn" value="$(arg respawn)"/>
      <arg name="robot_state_publisher" value="$(arg robot_state_publisher)"/>
    </include>
  </group>
</launch>

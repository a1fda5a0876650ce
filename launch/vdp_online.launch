<launch>
  <!-- VDP study, online stage: the Husky world, tf_node learning online, and (explore:=true) the relay that
       respawns the Husky at random poses every every_steps commands. -->
  <arg name="config" default="$(find tf_node)/config/vdp_online.yaml" doc="tf_node YAML"/>
  <arg name="world_config" default="$(find tf_node)/config/vdp_world.yaml" doc="bullet world YAML"/>
  <arg name="mode" default="lockstep" doc="lockstep | realtime"/>
  <arg name="fast" default="true" doc="no pacing to the wall clock"/>
  <arg name="gui" default="false"/>
  <arg name="seed" default="0" doc="seed of the world and of the respawn poses"/>
  <arg name="explore" default="true" doc="respawn the Husky at random poses (false: the thesis's run)"/>
  <arg name="every_steps" default="10" doc="commands between two respawns"/>

  <group>
    <!-- with the relay in between, the world listens on cmd_vel_applied -->
    <remap if="$(arg explore)" from="cmd_vel" to="cmd_vel_applied"/>
    <include file="$(find tf_node)/launch/husky_world.launch">
      <arg name="config" value="$(arg world_config)"/>
      <arg name="namespace" value="husky"/>
      <arg name="mode" value="$(arg mode)"/>
      <arg name="fast" value="$(arg fast)"/>
      <arg name="gui" value="$(arg gui)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="lockstep_timeout" value="0.5"/>
    </include>
  </group>
  <node if="$(arg explore)" ns="husky" name="vdp_explorer" pkg="tf_node" type="vdp_explorer" output="screen"
        required="true">
    <param name="mode" value="random"/>
    <param name="every_steps" value="$(arg every_steps)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="spawn_z" value="0.02"/>
  </node>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="true"/>
  </include>
</launch>

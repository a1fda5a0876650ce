<launch>
  <!-- VDP study, online stage: the Husky world, tf_node learning online, and the relay between them
       (explore:=true: it respawns the Husky at random poses every every_steps commands; false: it only forwards). -->
  <arg name="config" default="$(find tf_node)/config/vdp_online.yaml" doc="tf_node YAML"/>
  <arg name="world_config" default="$(find tf_node)/config/worlds/empty.yaml" doc="world YAML of the generic world (config/worlds/)"/>
  <arg name="mode" default="lockstep" doc="lockstep | realtime"/>
  <arg name="fast" default="true" doc="no pacing to the wall clock"/>
  <arg name="gui" default="false"/>
  <arg name="paused" default="false"
       doc="start the world paused; the study unpauses it once tf_node and the relay are connected"/>
  <arg name="lockstep_timeout" default="0.5"
       doc="0: never advance without an answer (the study, with paused:=true); 0.5: an interactive run starts by itself"/>
  <arg name="seed" default="0" doc="seed of the world and of the respawn poses"/>
  <arg name="explore" default="true" doc="respawn the Husky at random poses (false: the thesis's run)"/>
  <arg name="every_steps" default="10" doc="commands between two respawns"/>
  <arg name="web" default="false" doc="serve the web page (launch/web.launch; its URL with the token is in the log)"/>
  <arg name="web_port" default="8765"/>
  <arg name="web_token" default="" doc="empty: a random token printed in the log"/>
  <arg name="rviz" default="false" doc="start rviz with the study's view (config/rviz/) and the markers node"/>
  <arg name="record" default="false" doc="record tf_node's TF topics and stats (tf_node_record) into record_bag"/>
  <arg name="record_bag" default="vdp_recording.bag" doc="the recording: absolute, or relative to ROS_HOME"/>
  <arg name="max_steps" default="0"
       doc="the relay forwards this many commands, then no more: the lockstep world stops there (0 = no end)"/>

  <!-- the relay sits between tf_node (cmd_vel) and the world, which listens on cmd_vel_applied -->
  <include file="$(find tf_node)/launch/husky_world.launch">
      <arg name="world" value="$(arg world_config)"/>
      <arg name="cmd_vel" value="cmd_vel_applied"/>
      <!-- never publish a state twice: a run repeats bit for bit even where tf_node takes over a second -->
      <arg name="lockstep_resend_s" value="0.0"/>
      <arg name="namespace" value="husky"/>
      <arg name="mode" value="$(arg mode)"/>
      <arg name="fast" value="$(arg fast)"/>
      <arg name="gui" value="$(arg gui)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
      <arg name="paused" value="$(arg paused)"/>
  </include>
  <node ns="husky" name="vdp_explorer" pkg="tf_node" type="vdp_explorer" output="screen" required="true" clear_params="true">
    <param if="$(arg explore)" name="mode" value="random"/>
    <param unless="$(arg explore)" name="mode" value="none"/>
    <param name="every_steps" value="$(arg every_steps)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="spawn_z" value="0.02"/>
    <param name="max_steps" value="$(arg max_steps)"/>
  </node>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="true"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="record_bag" value="$(arg record_bag)"/>
  </include>
  <include if="$(arg web)" file="$(find tf_node)/launch/web.launch">
    <arg name="world" value="/husky"/>
    <arg name="odom_topic" value="/husky/odom"/>
    <arg name="limit_cycle_mu" value="1.0"/>
    <arg name="port" value="$(arg web_port)"/>
    <arg name="token" value="$(arg web_token)"/>
  </include>
  <group if="$(arg rviz)">
    <node pkg="tf_node" type="tf_node_markers" name="tf_node_markers" clear_params="true">
      <param name="study" value="vdp"/>
      <param name="odom_topic" value="/husky/odom"/>
    </node>
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(find tf_node)/config/rviz/vdp.rviz"/>
  </group>
</launch>

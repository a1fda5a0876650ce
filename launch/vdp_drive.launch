<launch>
  <!-- VDP study, drive stage: the trained network (checkpoint) steers the Husky from each start pose for
       steps_per_start control periods; the relay records the poses into record_csv. -->
  <arg name="config" default="$(find tf_node)/config/vdp_drive.yaml" doc="tf_node YAML (load_checkpoint)"/>
  <arg name="world_config" default="$(find tf_node)/config/worlds/empty.yaml" doc="world YAML of the generic world (config/worlds/)"/>
  <arg name="mode" default="lockstep"/>
  <arg name="fast" default="true"/>
  <arg name="gui" default="false"/>
  <arg name="paused" default="false"
       doc="start the world paused; the study unpauses it once tf_node and the relay are connected"/>
  <arg name="lockstep_timeout" default="0.5"
       doc="0: never advance without an answer (the study, with paused:=true); 0.5: an interactive run starts by itself"/>
  <arg name="seed" default="0"/>
  <arg name="starts" default="[[-2.3, 2.3, 0.0], [2.3, -2.3, 3.14159], [0.2, 0.1, 0.0], [-2.4, -0.8, 0.0]]"
       doc="start poses [x, y, yaw]"/>
  <arg name="web" default="false" doc="serve the web page (launch/web.launch; its URL with the token is in the log)"/>
  <arg name="web_port" default="8765"/>
  <arg name="web_token" default="" doc="empty: a random token printed in the log"/>
  <arg name="rviz" default="false" doc="start rviz with the study's view (config/rviz/) and the markers node"/>
  <arg name="steps_per_start" default="3000" doc="control periods per start (20 ms each)"/>
  <arg name="record_csv" default="$(env PWD)/vdp_trajectories.csv"/>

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
    <param name="mode" value="starts"/>
    <rosparam param="starts" subst_value="true">$(arg starts)</rosparam>
    <param name="steps_per_start" value="$(arg steps_per_start)"/>
    <param name="record_csv" value="$(arg record_csv)"/>
    <param name="spawn_z" value="0.02"/>
  </node>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="true"/>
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

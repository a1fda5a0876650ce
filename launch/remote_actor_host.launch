<launch>
  <!-- An actor host of tf_node.remote (docs/distributed.md): a bullet Husky world, the VDP relay and tf_node
       with remote.role: actor, all in the namespace /$(arg host) so that hosts do not collide in one graph.
       On this host: export ROS_IP=<its address> ROS_MASTER_URI=http://<learner host>:11311. -->
  <arg name="host" doc="this host's name and namespace, e.g. host1"/>
  <arg name="config" default="$(find tf_node)/config/remote_actor.yaml" doc="tf_node YAML (remote.role: actor)"/>
  <arg name="world_config" default="$(find tf_node)/config/worlds/empty.yaml" doc="world YAML of the generic world (config/worlds/; RL: husky_rl.yaml)"/>
  <arg name="seed" default="0" doc="seed of the world and of the relay's respawn poses"/>
  <arg name="explore" default="true" doc="respawn the Husky at random poses every every_steps commands"/>
  <arg name="every_steps" default="10"/>
  <arg name="lockstep_timeout" default="0.5" doc="the world advances after this long without an answer"/>
  <arg name="machine" default="" doc="a machine declared by the including file (remote_machines.launch); empty = here"/>
  <arg name="relay" default="true" doc="the VDP relay between tf_node and the world; false for RL TFs, which drive the world themselves (config:=remote_rl_actor.yaml world_config:=.../config/worlds/husky_rl.yaml)"/>

  <!-- several worlds share one master: none publishes /clock, every node runs on wall time -->
  <param name="/use_sim_time" value="false"/>
  <group ns="$(arg host)">
    <!-- the world, as launch/husky_world.launch starts it (written out here for the machine attribute, without
         robot_state_publisher); the relay sits between tf_node (cmd_vel) and the world (cmd_vel_applied), as in
         vdp_online.launch -->
    <group ns="husky">
      <param name="robot_description" command="$(find tf_node)/scripts/robot_description husky/husky.urdf"/>
      <rosparam command="load" file="$(find tf_node)/config/robots/husky_thesis_controllers.yaml"/>
      <rosparam command="load" file="$(find tf_node)/config/robots/husky_urdf_overrides.yaml"/>
      <rosparam command="load" file="$(find tf_node)/config/robots/husky_ground_truth.yaml"/>
      <node name="bullet_sim" pkg="tf_node" type="bullet_world" output="screen" required="true"
            machine="$(arg machine)" clear_params="true">
        <remap from="husky_velocity_controller/cmd_vel" to="cmd_vel_applied" if="$(arg relay)"/>
        <remap from="husky_velocity_controller/cmd_vel" to="cmd_vel" unless="$(arg relay)"/>
        <param name="world" value="$(arg world_config)" type="str"/>
        <param name="model" value="husky" type="str"/>
        <param name="spawn" value="joint_state_controller husky_velocity_controller" type="str"/>
        <param name="z" value="0.02"/>
        <param name="gui" value="false"/>
        <param name="mode" value="lockstep"/>
        <param name="fast" value="true"/>
        <param name="seed" value="$(arg seed)"/>
        <param name="publish_clock" value="false"/>
        <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
        <param name="lockstep_resend_s" value="1.0"/>
        <param name="paused" value="false"/>
        <param name="frame_prefix" value="$(arg host)/" type="str"/>
      </node>
    </group>
    <node if="$(arg relay)" ns="husky" name="vdp_explorer" pkg="tf_node" type="vdp_explorer" output="screen"
          required="true" machine="$(arg machine)" clear_params="true">
      <param if="$(arg explore)" name="mode" value="random"/>
      <param unless="$(arg explore)" name="mode" value="none"/>
      <param name="every_steps" value="$(arg every_steps)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="spawn_z" value="0.02"/>
    </node>
    <node pkg="tf_node" type="tf_node" name="tf_node" output="screen" required="true" machine="$(arg machine)" clear_params="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="config_file" value="$(arg config)"/>
      <param name="remote/host" value="$(arg host)"/>
    </node>
  </group>
</launch>

<launch>
  <!-- Case study 3 (RL): tf_node learns to drive two bullet Huskies to goals from reward alone.
       roslaunch tf_node rl_husky.launch [config:=...] [algorithm:=sac]; watch with
       rostopic echo /tf_node/evaluation, rostopic echo /tf_node/episodes, rqt_plot /tf_node/success_rate -->
  <arg name="config" default="$(find tf_node)/config/rl_husky.yaml"/>
  <arg name="world_config" default="$(find tf_node)/config/rl_husky_world.yaml"/>
  <arg name="seed" default="0"/>
  <arg name="output" default="screen"/>
  <arg name="required" default="true"/>
  <param name="/use_sim_time" value="false"/>
  <include file="$(find tf_node)/launch/husky_world.launch">
    <arg name="config" value="$(arg world_config)"/>
    <arg name="namespace" value="husky0"/>
    <arg name="mode" value="lockstep"/>
    <arg name="fast" value="true"/>
    <!-- An observation published before tf_node subscribed is republished after this long without an answer. -->
    <arg name="lockstep_timeout" value="2.0"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="publish_clock" value="false"/>
    <arg name="use_sim_time" value="false"/>
    <arg name="frame_prefix" value="husky0/"/>
  </include>
  <include file="$(find tf_node)/launch/husky_world.launch">
    <arg name="config" value="$(arg world_config)"/>
    <arg name="namespace" value="husky1"/>
    <arg name="mode" value="lockstep"/>
    <arg name="fast" value="true"/>
    <!-- An observation published before tf_node subscribed is republished after this long without an answer. -->
    <arg name="lockstep_timeout" value="2.0"/>
    <arg name="seed" value="$(eval arg('seed') + 1)"/>
    <arg name="publish_clock" value="false"/>
    <arg name="use_sim_time" value="false"/>
    <arg name="frame_prefix" value="husky1/"/>
  </include>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="required" value="$(arg required)"/>
  </include>
</launch>

<launch>
  <!-- Case study 3 (RL): tf_node learns from reward alone, with two actor-world pairs feeding one replay.
       roslaunch tf_node rl.launch task:=husky_goal     (or task:=ur10_reach; config:=... for your own)
       Watch: rostopic echo /tf_node/evaluation, rostopic echo /tf_node/episodes, rqt_plot /tf_node/success_rate -->
  <arg name="task" default="husky_goal" doc="husky_goal | ur10_reach"/>
  <arg name="config" default="$(find tf_node)/config/rl_$(arg task).yaml" doc="tf_node's config"/>
  <arg name="seed" default="0" doc="the worlds' seeds are seed and seed + 1"/>
  <arg name="output" default="screen"/>
  <param name="/use_sim_time" value="false"/>
  <include file="$(find tf_node)/launch/rl_$(arg task)_world.launch">
    <arg name="namespace" value="world0"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <include file="$(find tf_node)/launch/rl_$(arg task)_world.launch">
    <arg name="namespace" value="world1"/>
    <arg name="seed" value="$(eval arg('seed') + 1)"/>
  </include>
  <!-- required: when tf_node is done (episodes.max_env_steps) it exits, and the worlds with it. -->
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="required" value="true"/>
  </include>
</launch>

<launch>
  <!-- One Husky world for RL (tf_node's RL TFs reset it through its services): lockstep, fast, no /clock
       (several run under one master), frames prefixed with the namespace. Any Husky task's world: rl.launch
       starts two for task:=husky_goal, and an actor host of docs/distributed.md takes its config.
       roslaunch tf_node rl_husky_world.launch namespace:=world0 -->
  <arg name="namespace"/>
  <arg name="seed" default="0"/>
  <include file="$(find tf_node)/launch/husky_world.launch">
    <arg name="config" value="$(find tf_node)/config/rl_husky_world.yaml"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="frame_prefix" value="$(arg namespace)/"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="mode" value="lockstep"/>
    <arg name="fast" value="true"/>
    <arg name="publish_clock" value="false"/>
    <arg name="use_sim_time" value="false"/>
    <!-- An observation published before tf_node subscribed is republished after this long without an answer. -->
    <arg name="lockstep_timeout" value="2.0"/>
  </include>
</launch>

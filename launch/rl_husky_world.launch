<launch>
  <!-- One Husky world for RL (tf_node's RL TFs reset it through its services): the thesis's Husky in the generic
       world (husky_world.launch) with one 0.1 s control period per action, lockstep, fast, no /clock (several run
       under one master), frames prefixed with the namespace. Any Husky task's world: rl.launch starts two for
       task:=husky_goal, and an actor host of docs/distributed.md takes its world file.
       roslaunch tf_node rl_husky_world.launch namespace:=world0 -->
  <arg name="namespace"/>
  <arg name="seed" default="0"/>
  <arg name="respawn" default="false" doc="roslaunch starts the world again when it dies"/>
  <include file="$(find tf_node)/launch/husky_world.launch">
    <arg name="world" value="$(find tf_node)/config/worlds/husky_rl.yaml"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="frame_prefix" value="$(arg namespace)/"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="mode" value="lockstep"/>
    <arg name="fast" value="true"/>
    <arg name="publish_clock" value="false"/>
    <arg name="use_sim_time" value="false"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <!-- An observation published before tf_node subscribed is republished after this long without an answer. -->
    <arg name="lockstep_timeout" value="2.0"/>
    <!-- an actor may wait up to learners.max_wait_s for the learners: no second copy of a state meanwhile -->
    <arg name="lockstep_resend_s" value="0.0"/>
    <!-- no links' tf: the learners read odometry, and m worlds would each need one more process -->
    <arg name="robot_state_publisher" value="false"/>
  </include>
</launch>

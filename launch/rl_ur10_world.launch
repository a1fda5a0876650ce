<launch>
  <!-- One UR10 world for RL (tf_node's RL TFs reset it through its services): the thesis's UR10 in the generic
       world (ur10_world.launch) in config/worlds/ur10_rl.yaml (no camera: the task sees joint states; one 0.1 s
       control period per action), lockstep, fast, no /clock (several run under one master), frames prefixed
       with the namespace. Any UR10 task's world: rl.launch starts two for task:=ur10_reach.
       roslaunch tf_node rl_ur10_world.launch namespace:=world0 -->
  <arg name="namespace"/>
  <arg name="seed" default="0"/>
  <arg name="respawn" default="false" doc="roslaunch starts the world again when it dies"/>
  <include file="$(find tf_node)/launch/ur10_world.launch">
    <arg name="world" value="$(find tf_node)/config/worlds/ur10_rl.yaml"/>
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
    <arg name="sensor_rates" value="{}"/>  <!-- the world file has no camera -->
    <!-- no links' tf: the learners read joint states, and m worlds would each need one more process -->
    <arg name="robot_state_publisher" value="false"/>
  </include>
</launch>

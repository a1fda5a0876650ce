<launch>
  <!-- Case study 3 (RL): tf_node learns from reward alone, with two actor-world pairs feeding one replay.
       roslaunch tf_node rl.launch task:=husky_goal     (or task:=ur10_reach; config:=... for your own)
       Watch: rostopic echo /tf_node/evaluation, rostopic echo /tf_node/episodes, rqt_plot /tf_node/success_rate -->
  <arg name="task" default="husky_goal" doc="husky_goal | ur10_reach"/>
  <arg name="config" default="$(find tf_node)/config/rl_$(arg task).yaml" doc="tf_node's config"/>
  <arg name="seed" default="0" doc="the worlds' seeds are seed and seed + 1"/>
  <arg name="output" default="screen"/>
  <arg name="web" default="false" doc="serve the web page (launch/web.launch; its URL with the token is in the log)"/>
  <arg name="web_port" default="8765"/>
  <arg name="web_token" default="" doc="empty: a random token printed in the log"/>
  <arg name="world" default="$(eval {'husky_goal': 'rl_husky_world', 'ur10_reach': 'rl_ur10_world'}.get(task, 'rl_' + task + '_world'))"
       doc="the worlds' launch file (without .launch): a task's robot's RL world, else rl_TASK_world"/>
  <param name="/use_sim_time" value="false"/>
  <include file="$(find tf_node)/launch/$(arg world).launch">
    <arg name="namespace" value="world0"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
  <include file="$(find tf_node)/launch/$(arg world).launch">
    <arg name="namespace" value="world1"/>
    <arg name="seed" value="$(eval arg('seed') + 1)"/>
  </include>
  <!-- required: when tf_node is done (episodes.max_env_steps) it exits, and the worlds with it. -->
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="required" value="true"/>
  </include>
  <include if="$(arg web)" file="$(find tf_node)/launch/web.launch">
    <arg name="world" value="/world0"/>
    <arg name="odom_topic" value="$(eval '/world0/odom' if arg('task') == 'husky_goal' else '')"/>
    <arg name="port" value="$(arg web_port)"/>
    <arg name="token" value="$(arg web_token)"/>
  </include>
</launch>

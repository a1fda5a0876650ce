<launch>
  <!-- The learner host of tf_node.remote (docs/distributed.md): tf_node with remote.role: learner, its replay
       memory fed by actor hosts over /tf_node_remote/experience, its versions broadcast on the latched
       /tf_node_remote/parameters. The master runs here too (roscore, or this launch starts one).
       Set ROS_IP to this host's address first; actor hosts set ROS_MASTER_URI=http://THIS_HOST:11311. -->
  <arg name="config" default="$(find tf_node)/config/remote_learner.yaml"/>
  <arg name="required" default="false"/>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="$(arg required)"/>
  </include>
</launch>

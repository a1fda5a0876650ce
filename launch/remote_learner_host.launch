<launch>
  <!-- The learner host of tf_node.remote (docs/distributed.md): tf_node with remote.role: learner, its replay
       memory fed by actor hosts over /tf_node_remote/experience, its versions broadcast on the latched
       /tf_node_remote/parameters. The master runs on this host (roscore, or this launch starts one).
       On this host: export ROS_IP=<its address>; actor hosts: ROS_MASTER_URI=http://<its address>:11311. -->
  <arg name="config" default="$(find tf_node)/config/remote_learner.yaml" doc="tf_node YAML (remote.role: learner)"/>
  <arg name="machine" default="" doc="a machine declared by the including file (remote_machines.launch); empty = here"/>
  <arg name="required" default="false"/>
  <arg name="ns" default="/" doc="the node's namespace: another member of a learner group (learners.group) needs its own"/>
  <group ns="$(arg ns)">
    <node pkg="tf_node" type="tf_node" name="tf_node" output="screen" required="$(arg required)" machine="$(arg machine)" clear_params="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="config_file" value="$(arg config)"/>
    </node>
  </group>
</launch>

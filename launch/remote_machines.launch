<launch>
  <!-- One roslaunch on the learner host starts all three hosts over ssh (roslaunch <machine>). Before it, on
       the learner host: export ROS_IP=<its address> ROS_MASTER_URI=http://<its address>:11311, and make sure
       `ssh USER@HOST` works without a password and each host's key is in ~/.ssh/known_hosts (roslaunch uses
       paramiko and refuses unknown keys). Each host needs this package at the same path, set up with
       tools/setup.sh; tools/env_loader.sh sets ROS_IP there from its own address on the learner's subnet.
       roslaunch tf_node remote_machines.launch learner:=10.0.0.1 actor1:=10.0.0.2 actor2:=10.0.0.3 user:=ros -->
  <arg name="learner" doc="the learner host's address (this host)"/>
  <arg name="actor1" doc="the first actor host's address"/>
  <arg name="actor2" doc="the second actor host's address"/>
  <arg name="user" default="$(optenv USER ros)"/>
  <arg name="env_loader" default="$(find tf_node)/tools/env_loader.sh"
       doc="run on each host before its nodes: sources the venv and the catkin workspace there"/>
  <arg name="learner_config" default="$(find tf_node)/config/remote_learner.yaml"/>
  <arg name="actor_config" default="$(find tf_node)/config/remote_actor.yaml"/>

  <machine name="learner" address="$(arg learner)" user="$(arg user)" env-loader="$(arg env_loader)"/>
  <machine name="actor1" address="$(arg actor1)" user="$(arg user)" env-loader="$(arg env_loader)"/>
  <machine name="actor2" address="$(arg actor2)" user="$(arg user)" env-loader="$(arg env_loader)"/>

  <include file="$(find tf_node)/launch/remote_learner_host.launch">
    <arg name="config" value="$(arg learner_config)"/>
    <arg name="machine" value="learner"/>
  </include>
  <include file="$(find tf_node)/launch/remote_actor_host.launch">
    <arg name="host" value="host1"/>
    <arg name="config" value="$(arg actor_config)"/>
    <arg name="seed" value="1"/>
    <arg name="machine" value="actor1"/>
  </include>
  <include file="$(find tf_node)/launch/remote_actor_host.launch">
    <arg name="host" value="host2"/>
    <arg name="config" value="$(arg actor_config)"/>
    <arg name="seed" value="2"/>
    <arg name="machine" value="actor2"/>
  </include>
</launch>

<launch>
  <!-- The bullet robot node with the ur10 world (see docs/worlds.md). -->
  <arg name="config" default="$(find tf_node)/config/ur10_world.yaml" doc="world YAML (WorldConfig keys)"/>
  <arg name="gui" default="false" doc="open the pybullet GUI"/>
  <arg name="mode" default="realtime" doc="realtime | lockstep"/>
  <arg name="fast" default="false" doc="no pacing to the wall clock"/>
  <arg name="seed" default="0" doc="the world's one seed"/>
  <arg name="namespace" default="/" doc="namespace of the node's topics and services"/>
  <arg name="publish_clock" default="true" doc="publish /clock (one world per master)"/>
  <arg name="lockstep_timeout" default="0.0" doc="lockstep: seconds to wait for a command; 0 = forever"/>
  <arg name="frame_prefix" default="" doc="prefix of the tf frame ids (e.g. robot0/ for a second world)"/>
  <arg name="use_sim_time" default="true" doc="set /use_sim_time so that other nodes follow /clock"/>
  <arg name="camera_rate" default="10.0" doc="camera images per second in real-time mode"/>
  <arg name="paused" default="false" doc="start paused: nothing advances until unpause_physics or step_world"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <group ns="$(arg namespace)">
    <node name="bullet_sim" pkg="tf_node" type="bullet_sim" output="screen" required="true" clear_params="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="gui" value="$(arg gui)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="fast" value="$(arg fast)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="publish_clock" value="$(arg publish_clock)"/>
      <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
      <param name="frame_prefix" value="$(arg frame_prefix)" type="str"/>
      <param name="ur10/camera/rate" value="$(arg camera_rate)"/>
      <param name="paused" value="$(arg paused)"/>
    </node>
  </group>
</launch>

<launch>
  <!-- The closed-loop reaching evaluation over ROS (docs/reach.md): the bullet UR10 world in real time and
       tf_node acting with a trained closed-loop net (launch/reach_closed_loop.launch), and an evaluator that
       teleports the arm and the sphere for each episode (the spheres and start poses of the ROS-free
       evaluation with the same seed) and watches world -> ee_link over tf2. It ends the launch when done.
       roslaunch tf_node reach_eval_ros.launch episodes:=100 out:=$(pwd)/results/reach/closed_loop_ros.json -->
  <arg name="checkpoint" default="$(find tf_node)/data/reach/uniform/closed_final.pt"/>
  <arg name="episodes" default="100"/>
  <arg name="seed" default="100" doc="the study's seed + 100: the ROS-free evaluation's held-out spheres"/>
  <arg name="timeout_s" default="15.0" doc="sim seconds per episode"/>
  <arg name="out" default="" doc="JSON file for the results (empty: only the log)"/>
  <arg name="moving" default="false" doc="move the sphere during each episode (y0 + 0.15 sin(2 pi t / 10 s)); use seed 200"/>
  <include file="$(find tf_node)/launch/reach_closed_loop.launch">
    <arg name="checkpoint" value="$(arg checkpoint)"/>
  </include>
  <node pkg="tf_node" type="reach_eval_ros" name="reach_eval_ros" output="screen" required="true" clear_params="true">
    <param name="episodes" value="$(arg episodes)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="timeout_s" value="$(arg timeout_s)"/>
    <param name="out" value="$(arg out)"/>
    <param name="moving" value="$(arg moving)"/>
  </node>
</launch>

<launch>
  <!-- Closed-loop reaching over ROS (docs/reach.md): the bullet UR10 world and tf_node acting only
       (learning off, trained checkpoint loaded) with transfer_functions/ur10_reach.py.
       roslaunch tf_node reach_closed_loop.launch checkpoint:=$(pwd)/data/reach/uniform/closed_final.pt
       Move the sphere with the bullet node's set_model_state service (model "sphere"). -->
  <arg name="checkpoint" default="$(find tf_node)/data/reach/uniform/closed_final.pt"/>
  <arg name="loop" default="closed" doc="closed: next waypoint every image; open: goal joints (use goal.pt)"/>
  <arg name="gui" default="false"/>
  <arg name="fast" default="false"/>
  <arg name="camera_rate" default="4.0"
       doc="images per second: one per step of the net (transfer.params.step_seconds, 0.25 s), as it was trained"/>
  <include file="$(find tf_node)/launch/ur10_world.launch">
    <arg name="gui" value="$(arg gui)"/>
    <arg name="camera_rate" value="$(arg camera_rate)"/>
    <arg name="fast" value="$(arg fast)"/>
  </include>
  <node pkg="tf_node" type="tf_node" name="tf_node" output="screen">
    <rosparam command="load" file="$(find tf_node)/config/reach_node.yaml"/>
    <param name="config_file" value="$(find tf_node)/config/reach_node.yaml"/>
    <param name="offline/enabled" value="false"/>
    <param name="learners/start_learning" value="false"/>
    <param name="load_checkpoint" value="$(arg checkpoint)"/>
    <param name="transfer/params/loop" value="$(arg loop)"/>
    <!-- the closed-loop nets predict the step: output = joints + head (the node builds the model from this config; loading a checkpoint does not change kwargs) -->
    <param name="model/kwargs/residual" value="$(eval arg('loop') == 'closed')"/>
  </node>
</launch>

<launch>
  <!-- Closed-loop reaching over ROS (docs/reach.md): the bullet UR10 world and tf_node acting only
       (learning off, trained checkpoint loaded) with transfer_functions/ur10_reach.py.
       roslaunch tf_node reach_closed_loop.launch checkpoint:=$(pwd)/data/reach/uniform/closed_final.pt
       Move the sphere with the bullet node's set_model_state service (model "sphere"). -->
  <arg name="checkpoint" default="$(find tf_node)/data/reach/uniform/closed_final.pt"/>
  <arg name="loop" default="closed" doc="closed: next waypoint every image; open: goal joints (use goal.pt)"/>
  <arg name="goal_step" default="0.2" doc="closed loop: rad per step on the fastest joint (config/reach_full.yaml closed_loop.max_step)"/>
  <arg name="gui" default="false"/>
  <arg name="fast" default="false"/>
  <arg name="camera_rate" default="4.0"
       doc="images per second: one per step of the net (transfer.params.step_seconds, 0.25 s), as it was trained"/>
  <arg name="web" default="false" doc="serve the web page (launch/web.launch; its URL with the token is in the log)"/>
  <arg name="web_port" default="8765"/>
  <arg name="web_token" default="" doc="empty: a random token printed in the log"/>
  <arg name="rviz" default="false" doc="start rviz with the study's view (config/rviz/) and the markers node"/>
  <include file="$(find tf_node)/launch/ur10_world.launch">
    <arg name="gui" value="$(arg gui)"/>
    <arg name="camera_rate" value="$(arg camera_rate)"/>
    <arg name="fast" value="$(arg fast)"/>
  </include>
  <node pkg="tf_node" type="tf_node" name="tf_node" output="screen" clear_params="true">
    <rosparam command="load" file="$(find tf_node)/config/reach_node.yaml"/>
    <param name="config_file" value="$(find tf_node)/config/reach_node.yaml"/>
    <param name="offline/enabled" value="false"/>
    <param name="learners/start_learning" value="false"/>
    <param name="load_checkpoint" value="$(arg checkpoint)"/>
    <param name="transfer/params/loop" value="$(arg loop)"/>
    <!-- the closed-loop net estimates the goal and its output layer steps at most goal_step rad toward it; the
         open-loop net outputs the goal itself (the node builds the model from this config; a checkpoint of the
         other kind is refused at load: the step is a buffer in the state dict) -->
    <param name="model/kwargs/goal_step" value="$(eval arg('goal_step') if arg('loop') == 'closed' else 0.0)"/>
  </node>
  <include if="$(arg web)" file="$(find tf_node)/launch/web.launch">
    <arg name="world" value="/"/>
    <arg name="camera_topic" value="/camera/image_raw"/>
    <arg name="port" value="$(arg web_port)"/>
    <arg name="token" value="$(arg web_token)"/>
  </include>
  <group if="$(arg rviz)">  <!-- rviz's RobotModel reads the robot_description ur10_world.launch sets -->
    <node pkg="tf_node" type="tf_node_markers" name="tf_node_markers" clear_params="true">
      <param name="study" value="reach"/>
      <!-- closed loop: the net's goal estimate too (the open-loop net's output, reach/net_target, is its estimate) -->
      <param if="$(eval arg('loop') == 'closed')" name="node_config" value="$(find tf_node)/config/reach_node.yaml"/>
      <param if="$(eval arg('loop') == 'closed')" name="checkpoint" value="$(arg checkpoint)"/>
      <param name="goal_step" value="$(arg goal_step)"/>
    </node>
    <node pkg="rviz" type="rviz" name="rviz" args="-d $(find tf_node)/config/rviz/reach.rviz"/>
  </group>
</launch>

<launch>
  <!-- The smallest real closed loop: demo_world publishes states and a supervisor, tf_node learns online. -->
  <arg name="config" default="$(find tf_node)/config/demo_linear.yaml"/>
  <arg name="rate" default="200"/>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
  </include>
  <node pkg="tf_node" type="demo_world" name="demo_world" output="screen" clear_params="true">
    <param name="rate" value="$(arg rate)"/>
  </node>
</launch>

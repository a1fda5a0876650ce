<launch>
  <!-- The soak's nodes (python -m tf_node.studies.soak, make soak): the bullet Husky in real time and
       tf_node with the config the soak writes (a learner process, automatic checkpoints, the TF file watched). -->
  <arg name="config"/>
  <include file="$(find tf_node)/launch/husky_world.launch">
    <arg name="namespace" value="husky"/>
  </include>
  <node pkg="tf_node" type="tf_node" name="tf_node" output="screen" required="true" clear_params="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="config_file" value="$(arg config)"/>
  </node>
</launch>

<launch>
  <!-- VDP study, offline stage: tf_node trains on data/vdp/train.npz (make it with
       python -m tf_node.studies.vdp.dataset), then serves its services; save with ~save_checkpoint. -->
  <arg name="config" default="$(find tf_node)/config/vdp_offline.yaml" doc="tf_node YAML"/>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="true"/>
  </include>
</launch>

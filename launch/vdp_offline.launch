<launch>
  <!-- VDP study, offline stage: tf_node trains on data/vdp/train.npz (make it with
       python -m tf_node.studies.vdp.dataset), then serves its services; save with ~save_checkpoint. -->
  <arg name="config" default="$(find tf_node)/config/vdp_offline.yaml" doc="tf_node YAML"/>
  <arg name="web" default="false" doc="serve the web page (launch/web.launch; its URL with the token is in the log)"/>
  <arg name="web_port" default="8765"/>
  <arg name="web_token" default="" doc="empty: a random token printed in the log"/>
  <include file="$(find tf_node)/launch/tf_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="required" value="true"/>
  </include>
  <include if="$(arg web)" file="$(find tf_node)/launch/web.launch">
    <arg name="port" value="$(arg web_port)"/>
    <arg name="token" value="$(arg web_token)"/>
  </include>
</launch>

<launch>
  <!-- The web page of a running tf_node (docs/web.md): TF editor with error markers, controls, plots, the
       world, the log. It prints its URL with the token on the terminal (output="screen") and writes it to
       ROS_HOME/tf_node_web/page-PORT.url (mode 0600), never to the ROS logs:
         roslaunch tf_node web.launch [node:=/tf_node] [world:=/husky odom_topic:=/husky/odom limit_cycle_mu:=1.0]
         (UR10: world:=/ camera_topic:=/camera/image_raw)
       It binds 127.0.0.1 by default: from another machine use an ssh tunnel, not host:=0.0.0.0. -->
  <arg name="node" default="/tf_node" doc="the tf_node (resolved name) whose TF files, topics and services the page uses"/>
  <arg name="world" default="" doc="bullet_sim's namespace for pause/unpause/reset (e.g. /husky); empty: no world buttons"/>
  <arg name="odom_topic" default="" doc="nav_msgs/Odometry drawn in the top view (e.g. /husky/odom)"/>
  <arg name="limit_cycle_mu" default="0.0" doc="draw the Van der Pol limit cycle of this mu in the top view (VDP: 1.0)"/>
  <arg name="camera_topic" default="" doc="sensor_msgs/Image rgb8 shown live (e.g. /camera/image_raw)"/>
  <arg name="host" default="127.0.0.1"/>
  <arg name="port" default="8765"/>
  <arg name="token" default="" doc="empty: a new random token each start, printed on the terminal and in ROS_HOME/tf_node_web/page-PORT.url"/>
  <arg name="output" default="screen"/>
  <!-- named by its port: two pages (two ports) never share a node name, which would make the master shut the
       first one's ROS side down; a second page on a taken port stops and leaves the first alone -->
  <node pkg="tf_node" type="tf_node_web" name="tf_node_web_$(arg port)" output="$(arg output)" clear_params="true">
    <param name="node" value="$(arg node)"/>
    <param name="world" value="$(arg world)" type="str"/>
    <param name="odom_topic" value="$(arg odom_topic)" type="str"/>
    <param name="limit_cycle_mu" value="$(arg limit_cycle_mu)" type="double"/>
    <param name="camera_topic" value="$(arg camera_topic)" type="str"/>
    <param name="host" value="$(arg host)" type="str"/>
    <param name="port" value="$(arg port)" type="int"/>
    <param name="token" value="$(arg token)" type="str"/>
  </node>
</launch>

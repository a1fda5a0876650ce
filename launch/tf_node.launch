<launch>
  <!-- tf_node with a YAML config loaded into its private parameters, cleared first (clear_params): a key an
       earlier launch on the same master set, and this config does not, is not left in force.
       roslaunch tf_node tf_node.launch config:=/abs/path.yaml tf_files:="[my_tfs.py]" ns:=robot0
       [record:=true record_bag:=/abs/run.bag]: a bag of the TF topics and the stats (docs/bags.md) -->
  <arg name="config" default="$(find tf_node)/config/demo_linear.yaml"/>
  <arg name="tf_files" default="" doc="YAML list overriding transfer.files, e.g. [a.py, b.py]"/>
  <arg name="ns" default="/" doc="namespace of the node: relative TF topics resolve inside it"/>
  <arg name="node_name" default="tf_node"/>
  <arg name="output" default="screen"/>
  <arg name="required" default="false"/>
  <arg name="respawn" default="false"
       doc="roslaunch starts tf_node again when it dies; with load_checkpoint: auto it goes on from its newest checkpoint"/>
  <arg name="respawn_delay" default="0.0"/>
  <arg name="record" default="false"
       doc="record what the node's TFs read and write and its stats topics with rosbag record (tf_node_record)"/>
  <arg name="record_bag" default="tf_node_recording.bag"
       doc="the recording (rosbag record -O): absolute, or relative to ROS_HOME (~/.ros)"/>
  <group ns="$(arg ns)">
    <node pkg="tf_node" type="tf_node" name="$(arg node_name)" output="$(arg output)" required="$(arg required)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)" clear_params="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="config_file" value="$(arg config)"/>
      <rosparam if="$(eval tf_files != '')" param="transfer/files" subst_value="true">$(arg tf_files)</rosparam>
    </node>
    <node if="$(arg record)" pkg="tf_node" type="tf_node_record" name="$(arg node_name)_record" output="$(arg output)"
          args="--node $(arg node_name) --output $(arg record_bag)"/>
  </group>
</launch>

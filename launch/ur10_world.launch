<launch>
  <!-- The thesis's UR10 in the generic bullet world, as configuration only (docs/worlds.md): the arm's URDF
       (src/tf_node/sim/urdf/ur10.urdf, ur_description's names) fixed at the world origin, at its home pose,
       under ur_gazebo's arm_controller (config/robots/ur10_controllers.yaml), in the reaching study's scene
       (config/worlds/ur10_table.yaml: the table, the target sphere with its `sphere_pose` topic, the workspace
       camera on `camera/...`). Debian's robot_state_publisher sends the links' tf. -->
  <arg name="world" default="$(find tf_node)/config/worlds/ur10_table.yaml" doc="world YAML of the generic world (config/worlds/)"/>
  <arg name="gui" default="false" doc="open the pybullet GUI"/>
  <arg name="mode" default="realtime" doc="realtime | lockstep"/>
  <arg name="fast" default="false" doc="no pacing to the wall clock"/>
  <arg name="seed" default="0" doc="the world's one seed"/>
  <arg name="namespace" default="/" doc="namespace of the node's topics and services"/>
  <arg name="publish_clock" default="true" doc="publish /clock (one world per master)"/>
  <arg name="lockstep_timeout" default="0.0" doc="lockstep: seconds to wait for a command; 0 = forever"/>
  <arg name="lockstep_resend_s" default="1.0" doc="lockstep: publish an unanswered state again after this many wall seconds; 0 = never"/>
  <arg name="frame_prefix" default="" doc="prefix of the robot's tf frames (e.g. robot0/ for a second world)"/>
  <arg name="use_sim_time" default="true" doc="set /use_sim_time so that other nodes follow /clock"/>
  <arg name="camera_rate" default="10.0" doc="the workspace camera's images per second (its update_rate in the world file)"/>
  <arg name="paused" default="false" doc="start paused: nothing advances until unpause_physics or step_world"/>
  <arg name="respawn" default="false" doc="roslaunch starts the world again when it dies (then it is not required)"/>
  <arg name="robot_state_publisher" default="true" doc="start Debian's robot_state_publisher for the links' tf"/>
  <arg name="sensor_rates" default="{camera: $(arg camera_rate)}" doc="update_rate of the world file's sensors by name"/>

  <include file="$(find tf_node)/launch/robot_world.launch">
    <arg name="urdf" value="$(find tf_node)/src/tf_node/sim/urdf/ur10.urdf"/>
    <arg name="controllers" value="$(find tf_node)/config/robots/ur10_controllers.yaml"/>
    <arg name="spawn" value="joint_state_controller arm_controller"/>
    <arg name="world" value="$(arg world)"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="model" value="ur10"/>
    <arg name="node_name" value="bullet_sim"/>
    <arg name="fixed_base" value="true"/>
    <arg name="joint_positions" value="{shoulder_pan_joint: 0.0, shoulder_lift_joint: -1.5708, elbow_joint: 1.5708, wrist_1_joint: -1.5708, wrist_2_joint: -1.5708, wrist_3_joint: 0.0}"/>
    <arg name="sensor_rates" value="$(arg sensor_rates)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="fast" value="$(arg fast)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="paused" value="$(arg paused)"/>
    <arg name="publish_clock" value="$(arg publish_clock)"/>
    <arg name="use_sim_time" value="$(arg use_sim_time)"/>
    <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <arg name="lockstep_resend_s" value="$(arg lockstep_resend_s)"/>
    <arg name="frame_prefix" value="$(arg frame_prefix)"/>
    <arg name="respawn" value="$(arg respawn)"/>
    <arg name="robot_state_publisher" value="$(arg robot_state_publisher)"/>
  </include>
</launch>

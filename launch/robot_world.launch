<launch>
  <!-- Any robot in the generic bullet world, the way a Gazebo user starts one (docs/worlds.md):
         roslaunch tf_node robot_world.launch urdf:=/abs/robot.urdf controllers:=/abs/controllers.yaml \
             spawn:="joint_state_controller arm_controller" world:=/abs/world.yaml namespace:=robot1
       is, in Gazebo terms, empty_world.launch + <param robot_description command="xacro ..."> +
       spawn_model -param robot_description + rosparam load controllers.yaml + controller_manager spawner +
       robot_state_publisher. Two launches with the same world_name put two robots into one world. -->
  <arg name="urdf" default="" doc="a .urdf, a .xacro or a pybullet_data name; empty: the namespace's robot_description as it is"/>
  <arg name="xacro_args" default="" doc="xacro arguments, name:=value separated by spaces"/>
  <arg name="controllers" default="" doc="the ros_control controller YAML, loaded into the namespace (rosparam load)"/>
  <arg name="spawn" default="" doc="controllers to start, as controller_manager spawner is given them"/>
  <arg name="sensors" default="" doc="YAML with a 'sensors:' list on this robot's links, loaded into the namespace (they come with the robot into a shared world)"/>
  <arg name="urdf_overrides" default="" doc="YAML with 'urdf_overrides:' (links' inertial origin or mass, joints' effort or velocity limits) for a URDF you cannot edit, loaded into the namespace"/>
  <arg name="world" default="" doc="world YAML: objects and sensors (docs/worlds.md); empty: a ground plane"/>
  <arg name="namespace" default="/" doc="the robot's namespace: its topics, parameters and controllers"/>
  <arg name="model" default="" doc="its model name in the world; empty: the namespace's last part"/>
  <arg name="world_name" default="" doc="share one world: the first launch with a name hosts it, later ones join"/>
  <arg name="world_role" default="auto" doc="with world_name: auto (join a running host, else host) | host | join (wait for the host)"/>
  <arg name="x" default="0.0"/> <arg name="y" default="0.0"/> <arg name="z" default="0.0"/>
  <arg name="R" default="0.0"/> <arg name="P" default="0.0"/> <arg name="Y" default="0.0"/>
  <arg name="fixed_base" default="auto" doc="true | false | auto (fixed when the URDF's root link is 'world')"/>
  <arg name="frame_prefix" default="" doc="prefix of this robot's tf frames (e.g. robot1/) for two robots of one URDF"/>
  <arg name="gui" default="false" doc="open the pybullet GUI"/>
  <arg name="mode" default="realtime" doc="realtime | lockstep"/>
  <arg name="fast" default="false" doc="no pacing to the wall clock"/>
  <arg name="seed" default="0" doc="the world's one seed (sensor noise)"/>
  <arg name="paused" default="false" doc="start paused, as Gazebo's paused:=true"/>
  <arg name="publish_clock" default="true" doc="publish /clock (one world per master)"/>
  <arg name="use_sim_time" default="true" doc="set /use_sim_time so that other nodes follow /clock"/>
  <arg name="lockstep_timeout" default="0.0" doc="lockstep: seconds to wait for a command; 0 = forever"/>
  <arg name="lockstep_start_timeout" default="0.0" doc="lockstep: republish the first observation every this many s until the first answer, never advancing; 0 = off"/>
  <arg name="lockstep_resend_s" default="1.0" doc="lockstep: republish an unanswered observation after this many s; 0 = never"/>
  <arg name="sensor_rates" default="{}" doc="update_rate of world-file sensors by name, a YAML mapping {sensor: Hz} (0: every control period, as in Gazebo)"/>
  <arg name="joint_positions" default="{}" doc="start positions, a YAML mapping {joint: rad} (spawn_model's -J)"/>
  <arg name="robot_state_publisher" default="true" doc="start Debian's robot_state_publisher for the links' tf"/>
  <arg name="node_name" default="bullet_world" doc="the world node's name (husky_world.launch keeps the thesis's bullet_sim)"/>
  <arg name="respawn" default="false" doc="roslaunch starts the world again when it dies (then it is not required)"/>

  <param name="/use_sim_time" value="$(arg use_sim_time)"/>
  <group ns="$(arg namespace)">
    <param if="$(eval arg('urdf') != '')" name="robot_description"
           command="$(find tf_node)/scripts/robot_description $(arg urdf) $(arg xacro_args)"/>
    <rosparam if="$(eval arg('controllers') != '')" command="load" file="$(arg controllers)"/>
    <rosparam if="$(eval arg('sensors') != '')" command="load" file="$(arg sensors)"/>
    <rosparam if="$(eval arg('urdf_overrides') != '')" command="load" file="$(arg urdf_overrides)"/>

    <!-- clear_params: nothing a previous launch left under ~ (an old spawn list, a world file) stays in force -->
    <node name="$(arg node_name)" pkg="tf_node" type="bullet_world" output="screen" required="$(eval not respawn)"
          respawn="$(arg respawn)" clear_params="true">
      <param name="world" value="$(arg world)" type="str"/>
      <param name="world_name" value="$(arg world_name)" type="str"/>
      <param name="world_role" value="$(arg world_role)" type="str"/>
      <param name="model" value="$(arg model)" type="str"/>
      <param name="spawn" value="$(arg spawn)" type="str"/>
      <param name="x" value="$(arg x)"/> <param name="y" value="$(arg y)"/> <param name="z" value="$(arg z)"/>
      <param name="R" value="$(arg R)"/> <param name="P" value="$(arg P)"/> <param name="Y" value="$(arg Y)"/>
      <param name="fixed_base" value="$(arg fixed_base)" type="str"/>
      <param name="frame_prefix" value="$(arg frame_prefix)" type="str"/>
      <param name="gui" value="$(arg gui)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="fast" value="$(arg fast)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="paused" value="$(arg paused)"/>
      <param name="publish_clock" value="$(arg publish_clock)"/>
      <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
      <param name="lockstep_resend_s" value="$(arg lockstep_resend_s)"/>
      <param name="lockstep_start_timeout" value="$(arg lockstep_start_timeout)"/>
      <rosparam param="joint_positions" subst_value="true">$(arg joint_positions)</rosparam>
      <rosparam param="sensor_rates" subst_value="true">$(arg sensor_rates)</rosparam>
    </node>

    <node if="$(arg robot_state_publisher)" name="robot_state_publisher" pkg="robot_state_publisher"
          type="robot_state_publisher" clear_params="true">
      <param name="publish_frequency" value="50.0"/>
      <!-- robot_state_publisher joins tf_prefix and the link with a '/' of its own: robot1/ would give robot1//link -->
      <param name="tf_prefix" value="$(eval arg('frame_prefix').rstrip('/'))" type="str"/>
    </node>
  </group>
</launch>

<launch>
  <!-- One Panda world of the reaching study (issue #26), as a user would start their own robot for tf_node:
       robot_world.launch with the Panda's URDF and controller YAML, lockstep and fast, no /clock (several run
       under one master), no robot_state_publisher (the task reads joint_states only). -->
  <arg name="namespace"/>
  <arg name="seed" default="0"/>
  <include file="$(find tf_node)/launch/robot_world.launch">
    <arg name="urdf" value="franka_panda/panda.urdf"/>
    <arg name="controllers" value="$(find tf_node)/config/robots/panda_rl_controllers.yaml"/>
    <arg name="spawn" value="joint_state_controller arm_controller"/>
    <arg name="world" value="$(find tf_node)/config/worlds/rl_panda_reach.yaml"/>
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="model" value="panda"/>
    <arg name="fixed_base" value="true"/>
    <arg name="joint_positions" value="{panda_joint1: 0.0, panda_joint2: -0.785, panda_joint3: 0.0, panda_joint4: -2.356, panda_joint5: 0.0, panda_joint6: 1.571, panda_joint7: 0.785}"/>
    <arg name="frame_prefix" value="$(arg namespace)/"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="mode" value="lockstep"/>
    <arg name="fast" value="true"/>
    <arg name="publish_clock" value="false"/>
    <arg name="use_sim_time" value="false"/>
    <!-- An observation published before tf_node subscribed is republished after 2 s without an answer; after
         tf_node's first answer the world waits for every answer, however long tf_node stalls (a loaded
         machine): an advance without one would pair an observation with the wrong next state. -->
    <arg name="lockstep_start_timeout" value="2.0"/>
    <arg name="lockstep_timeout" value="0.0"/>
    <!-- an actor may wait up to learners.max_wait_s for the learners: no second copy of a state meanwhile -->
    <arg name="lockstep_resend_s" value="0.0"/>
    <arg name="robot_state_publisher" value="false"/>
  </include>
</launch>

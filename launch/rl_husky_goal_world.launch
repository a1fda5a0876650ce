<launch>
  <!-- Deprecated (issue #28): the old name of rl_husky_world.launch, kept so that commands and launch files written
       against it keep working. Use rl_husky_world.launch: the world is the same for every task. -->
  <arg name="namespace"/>
  <arg name="seed" default="0"/>
  <include file="$(find tf_node)/launch/rl_husky_world.launch">
    <arg name="namespace" value="$(arg namespace)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>
</launch>

<?xml version="1.0"?>
<!-- The red target sphere (radius 0.04 m). Visual only, no collision: a marker the arm can reach into without
     pushing it. Load with fixed_base so it floats where it is placed. -->
<robot name="sphere">
  <material name="red"><color rgba="0.9 0.1 0.1 1"/></material>
  <link name="sphere_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="red"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="6.4e-5" ixy="0" ixz="0" iyy="6.4e-5" iyz="0" izz="6.4e-5"/>
    </inertial>
  </link>
</robot>

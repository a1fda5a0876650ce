<?xml version="1.0"?>
<!-- A block table under the UR10 workspace cuboid: 0.6 m (x) x 1.2 m (y), top at z = 0.15 m (model origin at
     the floor, centre of the footprint). Static: load with fixed_base. -->
<robot name="table">
  <material name="wood"><color rgba="0.6 0.45 0.3 1"/></material>
  <link name="table_link">
    <visual>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.6 1.2 0.15"/></geometry>
      <material name="wood"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><box size="0.6 1.2 0.15"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="2.44" ixy="0" ixz="0" iyy="0.64" iyz="0" izz="3.0"/>
    </inertial>
  </link>
</robot>

<?xml version="1.0"?>
<!-- UR10 arm from its published DH parameters (d1=0.1273, a2=-0.612, a3=-0.5723, d4=0.163941, d5=0.1157,
     d6=0.0922) in the ros-industrial ur_description layout (same link and joint names, same zero pose: the arm
     stretched along +x of base_link). The DH offsets are split like ur_description does: shoulder offset
     0.220941 and elbow offset -0.1719 along y, wrist_1 length d4 - elbow_offset - shoulder_offset, so the total
     lateral offset is d4. Geometry is primitive cylinders (no meshes); masses from the UR10 data
     (base 4.0, shoulder 7.778, upper arm 12.93, forearm 3.87, wrists 1.96/1.96/0.202), inertias of the
     cylinders. Limits: +-2 pi except the elbow (+-pi); efforts and velocities from the UR10 data sheet.
     Frames: base_link (ROS, x forward), base (DH base, rotated pi about z), ee_link (x along the tool axis),
     tool0 (z along the tool axis, REP-199 style). Generated once by a short script; edit numbers with care. -->
<robot name="ur10">
  <material name="grey"><color rgba="0.6 0.6 0.65 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.1"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.1"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0105583" ixy="0" ixz="0" iyy="0.0105583" iyz="0" izz="0.01445"/>
    </inertial>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1273" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.16"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="shoulder_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.18"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.18"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="7.778"/>
      <inertia ixx="0.0319384" ixy="0" ixz="0" iyy="0.0319384" iyz="0" izz="0.0218756"/>
    </inertial>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0.220941 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330.0" velocity="2.16"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="upper_arm_link">
    <visual>
      <origin xyz="0 0 0.306" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.612"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.306" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.612"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.306" rpy="0 0 0"/>
      <mass value="12.93"/>
      <inertia ixx="0.415208" ixy="0" ixz="0" iyy="0.415208" iyz="0" izz="0.023274"/>
    </inertial>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="0 -0.1719 0.612" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.15"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="forearm_link">
    <visual>
      <origin xyz="0 0 0.28615" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.5723"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.28615" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.5723"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.28615" rpy="0 0 0"/>
      <mass value="3.87"/>
      <inertia ixx="0.107587" ixy="0" ixz="0" iyy="0.107587" iyz="0" izz="0.00391837"/>
    </inertial>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="0 0 0.5723" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="wrist_1_link">
    <visual>
      <origin xyz="0 0.05745 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0.05745 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.05745 0" rpy="1.5707963267948966 0 0"/>
      <mass value="1.96"/>
      <inertia ixx="0.00334425" ixy="0" ixz="0" iyy="0.00334425" iyz="0" izz="0.0019845"/>
    </inertial>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0.1149 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="wrist_2_link">
    <visual>
      <origin xyz="0 0 0.05785" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05785" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.05785" rpy="0 0 0"/>
      <mass value="1.96"/>
      <inertia ixx="0.00334425" ixy="0" ixz="0" iyy="0.00334425" iyz="0" izz="0.0019845"/>
    </inertial>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.1157" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="54.0" velocity="3.2"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="wrist_3_link">
    <visual>
      <origin xyz="0 0.0461 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0.0461 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.0461 0" rpy="1.5707963267948966 0 0"/>
      <mass value="0.202"/>
      <inertia ixx="0.000209996" ixy="0" ixz="0" iyy="0.000209996" iyz="0" izz="0.000204525"/>
    </inertial>
  </link>

  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="ee_link"/>
    <origin xyz="0 0.0922 0" rpy="0 0 1.5707963267948966"/>
  </joint>

  <link name="ee_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0.0922 0" rpy="-1.5707963267948966 0 0"/>
  </joint>

  <link name="tool0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>

</robot>

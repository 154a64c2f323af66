<?xml version="1.0"?>
<!--
  Planar three-link arm of lagbang's own, for tests and benchmarks (issue 19).

  Three uniform slender links in the vertical x-z plane, joint axes along -y (a
  positive angle lifts a link towards +z, as robots/double_pendulum.urdf), each joint
  angle relative to the previous link; at zero angle the arm lies along +x.

  link   length   mass    inertia about its centre (m l^2 / 12)   effort limit
  1      0.5 m    8 kg    0.166667 kg m^2                          150 N m
  2      0.4 m    5 kg    0.066667 kg m^2                           80 N m
  3      0.3 m    2 kg    0.015 kg m^2                              30 N m

  Holding the arm horizontal against gravity (9.81 m/s^2) takes 74.6, 20.6 and
  2.9 N m: every joint can lift its links from anywhere. Position limits +-pi,
  velocity limits 6 rad/s. Visuals are primitives, no meshes.
-->
<robot name="three_link">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <material name="green"><color rgba="0.2 0.7 0.3 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="6"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.16666666666666666" iyz="0" izz="0.16666666666666666"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="80" velocity="6"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.06666666666666667" iyz="0" izz="0.06666666666666667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.4"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <joint name="wrist" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="30" velocity="6"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.015" iyz="0" izz="0.015"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.3"/></geometry>
      <material name="green"/>
    </visual>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
</robot>

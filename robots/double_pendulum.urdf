<?xml version="1.0"?>
<!--
  Double pendulum manipulator of the thesis, Example 5.4 (eq. 5.6).

  Two uniform links of length l1 = l2 = 0.5 m, masses m1 = 50 kg and m2 = 30 kg,
  inertias I1 = 5 and I2 = 3 kg m^2 about their centres of mass (mid-length),
  moving in the vertical x-z plane. At zero angle both links lie along +x; both
  joint axes point along -y, so a positive angle lifts a link towards +z and,
  with gravity (0, 0, -9.81), Pinocchio's bias forces rnea(q, v, 0) equal the H
  of eq. (5.6) exactly (H belongs on the left: M q'' + H = u; see NOTES.md).
  Joint 2 is measured relative to link 1.

  Effort limits: 350 N m (shoulder) and 100 N m (elbow), as in the thesis.
  Position limits: +-pi on both joints, a half turn either way, well beyond the
  Ex. 5.4 motion (q1: 0 -> -pi/3, q2: 0 -> 2 pi/3). Velocity limits: 20 rad/s.
  Only the inertia about the joint axis (iyy) enters the planar dynamics; ixx
  and izz are set to those of a slender rod (small about its own axis).
  Visuals are primitives (cylinders and spheres), no meshes.
-->
<robot name="double_pendulum">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="350" velocity="20"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="5" iyz="0" izz="5"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="20"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="3" iyz="0" izz="3"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="grey"/>
    </visual>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="orange"/>
    </visual>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
</robot>

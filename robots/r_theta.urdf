<?xml version="1.0"?>
<!--
  R-theta manipulator of the thesis, Example 5.2 (eq. 5.4).

  A revolute joint "theta" about +z (horizontal plane) carries a massless arm
  along which a prismatic joint "r" (axis +x of the arm) slides a unit point
  mass (1 kg, zero rotational inertia). The arm and base have no mass, so
  M = diag(r^2, 1) and the dynamics are exactly eq. (5.4):
      r''     = r theta'^2 + u1,
      theta'' = -2 r' theta' / r + u2 / r^2.
  Gravity (0, 0, -9.81) is normal to the plane of motion and does no work.

  Joint order, hence lagbang.Robot state order, is [theta, r, theta', r'] and
  control order [u2 (torque), u1 (force)]; eq. (5.4)'s state is
  [x1, x2, x3, x4] = [r, r', theta, theta'].

  Effort limits: 1 N m (theta) and 1 N (r). Position limits: theta in [-pi, pi]
  (Ex. 5.2 goes 0 -> pi/2); r in [0.2, 2] m keeps r > 0, where M is positive
  definite. Velocity limits: 10 rad/s and 10 m/s. Visuals are primitives.
-->
<robot name="r_theta">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="theta" type="revolute">
    <parent link="base_link"/>
    <child link="arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="1" velocity="10"/>
  </joint>

  <link name="arm">
    <visual>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <geometry><box size="2 0.03 0.03"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="r" type="prismatic">
    <parent link="arm"/>
    <child link="mass"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.2" upper="2" effort="1" velocity="10"/>
  </joint>

  <link name="mass">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
</robot>

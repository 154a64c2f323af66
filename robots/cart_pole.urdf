<?xml version="1.0"?>
<!--
  Cart-pole: a cart on a horizontal rail (prismatic joint "cart", along +x) carrying a
  pole on a pin (revolute joint "pole", about +y, at the cart's origin).

  Cart: mass 1.0 kg. Pole: mass 0.25 kg, centre of mass 0.5 m up the pole (a 1 m
  pole), inertia iyy = 0.02 kg m^2 about its centre of mass (about m L^2 / 12).
  At zero angle the pole stands upright along +z; a positive angle tips it towards
  +x. Gravity (0, 0, -9.81) m/s^2. Only the cart is driven: effort 20 N. The pole is
  unactuated (effort 0). Position limits: +-5 m and +-pi rad; velocity limits 10 m/s
  and 20 rad/s. tests/test_symbolic.py checks that Pinocchio's dynamics of this file
  equal those of the cart-pole's Lagrangian (sympy.physics.mechanics), to 1e-10.
-->
<robot name="cart_pole">
  <link name="rail"/>

  <joint name="cart" type="prismatic">
    <parent link="rail"/>
    <child link="cart_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" effort="20" velocity="10"/>
  </joint>

  <link name="cart_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual>
      <geometry><box size="0.3 0.2 0.1"/></geometry>
    </visual>
  </link>

  <joint name="pole" type="revolute">
    <parent link="cart_link"/>
    <child link="pole_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="20"/>
  </joint>

  <link name="pole_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="1.0"/></geometry>
    </visual>
  </link>
</robot>

<?xml version="1.0"?>
<!--
  twinlab cart-pole.
  Parameters after Gymnasium's CartPole (cart 1.0 kg, pole 0.1 kg, pole half-length 0.5 m,
  force limit 10 N): the pole is a uniform rod of length 1.0 m and radius 0.02 m, so its
  centre of mass is 0.5 m above the hinge and its inertia about the COM is
  Iyy = m (3 r^2 + L^2) / 12 = 0.1 * (3 * 0.0004 + 1) / 12 = 8.3433e-3 kg m^2.
  The cart is a 0.4 x 0.3 x 0.2 m box of 1.0 kg. The rail is fixed to the world; the cart
  slides along +x (prismatic, limits +-4.8 m); the pole hinges about +y, so a positive
  joint angle tilts the pole top towards +x. No <collision>: the cart-pole needs no contacts.
  The analytic model reads cart mass, pole mass, hinge-to-COM distance and pole inertia
  from this file.
-->
<robot name="cartpole">
  <material name="rail_grey"><color rgba="0.45 0.45 0.5 1"/></material>
  <material name="cart_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="pole_orange"><color rgba="0.95 0.55 0.1 1"/></material>

  <link name="rail">
    <visual>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="10.0 0.05 0.04"/></geometry>
      <material name="rail_grey"/>
    </visual>
  </link>

  <joint name="cart_slider" type="prismatic">
    <parent link="rail"/>
    <child link="cart"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.8" upper="4.8" effort="10" velocity="100"/>
  </joint>

  <link name="cart">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0108333" ixy="0" ixz="0" iyy="0.0166667" iyz="0" izz="0.0208333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.3 0.2"/></geometry>
      <material name="cart_blue"/>
    </visual>
  </link>

  <joint name="pole_hinge" type="continuous">
    <parent link="cart"/>
    <child link="pole"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="pole">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0083433" ixy="0" ixz="0" iyy="0.0083433" iyz="0" izz="0.00002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="1.0"/></geometry>
      <material name="pole_orange"/>
    </visual>
  </link>
</robot>

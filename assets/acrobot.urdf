<?xml version="1.0"?>
<!--
  twinlab acrobot: two links in the x-z plane, the shoulder passive, the elbow driven.
  Parameters of the acrobot in Drake's examples (R. Tedrake, "Underactuated Robotics",
  chapter 3, after M. W. Spong, "The swing up control problem for the Acrobot", IEEE
  Control Systems 15(1), 1995): m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, lc1 = 0.5 m,
  lc2 = 1 m, thin rods, so Ic1 = m1 l1^2 / 12 = 1/12 and Ic2 = m2 l2^2 / 12 = 1/3 kg m^2
  about the COMs (1/3 and 4/3 about the joints), no joint damping.
  Zero joint angles are the upright equilibrium: both links point along +z. Both joints
  turn about +y, so a positive angle tilts a link's far end towards +x.
  No <collision>: the acrobot needs no contacts.
-->
<robot name="acrobot">
  <material name="base_grey"><color rgba="0.45 0.45 0.5 1"/></material>
  <material name="link_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.1 1"/></material>

  <link name="base">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.2 0.2"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper_link"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0"/>
  </joint>

  <link name="upper_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0833333333" ixy="0" ixz="0" iyy="0.0833333333" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="link_blue"/>
    </visual>
  </link>

  <joint name="elbow" type="continuous">
    <parent link="upper_link"/>
    <child link="lower_link"/>
    <origin xyz="0 0.1 1.0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0"/>
  </joint>

  <link name="lower_link">
    <inertial>
      <origin xyz="0 0 1.0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.3333333333" ixy="0" ixz="0" iyy="0.3333333333" iyz="0" izz="0.0001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 1.0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="2.0"/></geometry>
      <material name="link_orange"/>
    </visual>
  </link>
</robot>

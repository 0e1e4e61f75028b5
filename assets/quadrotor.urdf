<?xml version="1.0"?>
<!--
  twinlab quadrotor (after Faessler and Fontana, "Theory and Math Behind RPG Quadrotor Control"). Mass, arm length and inertia as the rpg_quadrotor_control
  defaults: total mass 0.73 kg, arm l = 0.17 m, inertia diag(0.007, 0.007, 0.012) kg m^2 (the
  composite about the COM is diag(0.0070151, 0.0070151, 0.0120000): the rotors' 2 cm height)
  (base_link 0.69 kg plus four 0.01 kg rotor discs on fixed joints at (+-l/sqrt2, +-l/sqrt2,
  0.02); the base inertia is the total minus the rotors' in-plane parallel-axis and own terms,
  which leaves out their height).
  Rotor numbering and spin directions follow eq. (1): rotor 1 at (+,+), 2 at (+,-), 3 at (-,-),
  4 at (-,+); rotors 1 and 3 give +kappa f yaw torque, 2 and 4 -kappa f.
  What URDF cannot say (rotor polynomials, motor time constant, drag, battery, latency,
  noise) is in quadrotor.toml beside this file. The analytic model reads mass and inertia
  (composited over the fixed links) from here.
-->
<robot name="quadrotor">
  <material name="frame"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="prop_cw"><color rgba="0.9 0.3 0.2 0.8"/></material>
  <material name="prop_ccw"><color rgba="0.2 0.6 0.9 0.8"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.6900"/>
      <inertia ixx="6.3815942e-03" ixy="0" ixz="0" iyy="6.3815942e-03" iyz="0" izz="1.0763355e-02"/>
    </inertial>
    <visual><geometry><box size="0.10 0.07 0.04"/></geometry><material name="frame"/></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0.7853982"/><geometry><box size="0.340 0.015 0.01"/></geometry><material name="frame"/></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 -0.7853982"/><geometry><box size="0.340 0.015 0.01"/></geometry><material name="frame"/></visual>
  </link>
  <joint name="rotor_1_mount" type="fixed">
    <parent link="base_link"/><child link="rotor_1"/>
    <origin xyz="0.120208 0.120208 0.02" rpy="0 0 0"/>
  </joint>
  <link name="rotor_1">
    <inertial><mass value="0.01"/><inertia ixx="1.010146e-05" ixy="0" ixz="0" iyy="1.010146e-05" iyz="0" izz="2.016125e-05"/></inertial>
    <visual><geometry><cylinder radius="0.0635" length="0.005"/></geometry><material name="prop_cw"/></visual>
  </link>
  <joint name="rotor_2_mount" type="fixed">
    <parent link="base_link"/><child link="rotor_2"/>
    <origin xyz="0.120208 -0.120208 0.02" rpy="0 0 0"/>
  </joint>
  <link name="rotor_2">
    <inertial><mass value="0.01"/><inertia ixx="1.010146e-05" ixy="0" ixz="0" iyy="1.010146e-05" iyz="0" izz="2.016125e-05"/></inertial>
    <visual><geometry><cylinder radius="0.0635" length="0.005"/></geometry><material name="prop_ccw"/></visual>
  </link>
  <joint name="rotor_3_mount" type="fixed">
    <parent link="base_link"/><child link="rotor_3"/>
    <origin xyz="-0.120208 -0.120208 0.02" rpy="0 0 0"/>
  </joint>
  <link name="rotor_3">
    <inertial><mass value="0.01"/><inertia ixx="1.010146e-05" ixy="0" ixz="0" iyy="1.010146e-05" iyz="0" izz="2.016125e-05"/></inertial>
    <visual><geometry><cylinder radius="0.0635" length="0.005"/></geometry><material name="prop_cw"/></visual>
  </link>
  <joint name="rotor_4_mount" type="fixed">
    <parent link="base_link"/><child link="rotor_4"/>
    <origin xyz="-0.120208 0.120208 0.02" rpy="0 0 0"/>
  </joint>
  <link name="rotor_4">
    <inertial><mass value="0.01"/><inertia ixx="1.010146e-05" ixy="0" ixz="0" iyy="1.010146e-05" iyz="0" izz="2.016125e-05"/></inertial>
    <visual><geometry><cylinder radius="0.0635" length="0.005"/></geometry><material name="prop_ccw"/></visual>
  </link>
</robot>

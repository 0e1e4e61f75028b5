<?xml version="1.0"?>
<!--
  twinlab particle (course notes "Dynamical systems in robotics", section 5.1): a 1 kg sphere (r = 0.1 m, I = 2/5 m r^2 = 0.004 kg m^2)
  on a frictionless prismatic joint along +x, fixed rail, no damping, no contacts.
  The analytic model reads the mass from this file.
-->
<robot name="particle">
  <material name="rail_grey"><color rgba="0.45 0.45 0.5 1"/></material>
  <material name="mass_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <link name="rail">
    <visual>
      <origin xyz="0.5 0 -0.12" rpy="0 0 0"/>
      <geometry><box size="4.0 0.04 0.04"/></geometry>
      <material name="rail_grey"/>
    </visual>
  </link>
  <joint name="slider" type="prismatic">
    <parent link="rail"/>
    <child link="particle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-20" upper="20" effort="100" velocity="100"/>
  </joint>
  <link name="particle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="mass_blue"/>
    </visual>
  </link>
</robot>

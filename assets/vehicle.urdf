<?xml version="1.0"?>
<!--
  twinlab vehicle (course notes "Dynamical systems in robotics", section 5.3): a 1:10-scale car for the kinematic bicycle model.
  Wheelbase L = 0.40 m, track 0.30 m, wheel radius 0.05 m. The chassis frame is the centre of
  the rear axle (the kinematic model's reference point); the chassis COM sits mid-wheelbase
  at axle height. Chassis 2.0 kg (box 0.5 x 0.25 x 0.08 m inertia), wheels 0.1 kg each
  (I_axle = m r^2 / 2), steering knuckles 0.05 kg. Front wheels steer on revolute joints
  about z (limits +-0.6 rad = the model's phi_max); rear wheels are driven. Wheels touch the
  ground through spheres of the wheel radius (drawn as cylinders); tyre friction is Coulomb
  (mu set by the scenario). The analytic model reads L and phi_max from this file.
-->
<robot name="vehicle">
  <material name="body_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="tyre_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="knuckle_grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="chassis">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.011483" ixy="0" ixz="0" iyy="0.042733" iyz="0" izz="0.052083"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0.04" rpy="0 0 0"/>
      <geometry><box size="0.5 0.22 0.06"/></geometry>
      <material name="body_blue"/>
    </visual>
  </link>

  <joint name="rear_left_wheel" type="continuous">
    <parent link="chassis"/><child link="rear_left"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="rear_left">
    <inertial><mass value="0.1"/><inertia ixx="7e-5" ixy="0" ixz="0" iyy="1.25e-4" iyz="0" izz="7e-5"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="tyre_black"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>

  <joint name="rear_right_wheel" type="continuous">
    <parent link="chassis"/><child link="rear_right"/>
    <origin xyz="0 -0.15 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="rear_right">
    <inertial><mass value="0.1"/><inertia ixx="7e-5" ixy="0" ixz="0" iyy="1.25e-4" iyz="0" izz="7e-5"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="tyre_black"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>

  <joint name="front_left_steer" type="revolute">
    <parent link="chassis"/><child link="front_left_knuckle"/>
    <origin xyz="0.4 0.15 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="5" velocity="10"/>
  </joint>
  <link name="front_left_knuckle">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><box size="0.02 0.02 0.02"/></geometry><material name="knuckle_grey"/></visual>
  </link>
  <joint name="front_left_wheel" type="continuous">
    <parent link="front_left_knuckle"/><child link="front_left"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="front_left">
    <inertial><mass value="0.1"/><inertia ixx="7e-5" ixy="0" ixz="0" iyy="1.25e-4" iyz="0" izz="7e-5"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="tyre_black"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>

  <joint name="front_right_steer" type="revolute">
    <parent link="chassis"/><child link="front_right_knuckle"/>
    <origin xyz="0.4 -0.15 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="5" velocity="10"/>
  </joint>
  <link name="front_right_knuckle">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><geometry><box size="0.02 0.02 0.02"/></geometry><material name="knuckle_grey"/></visual>
  </link>
  <joint name="front_right_wheel" type="continuous">
    <parent link="front_right_knuckle"/><child link="front_right"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <link name="front_right">
    <inertial><mass value="0.1"/><inertia ixx="7e-5" ixy="0" ixz="0" iyy="1.25e-4" iyz="0" izz="7e-5"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5707963 0 0"/><geometry><cylinder radius="0.05" length="0.03"/></geometry><material name="tyre_black"/></visual>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
</robot>

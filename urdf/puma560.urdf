<?xml version="1.0"?>
<!--
  PUMA 560 with a six-axis force wrist and the Stanford-style finger force sensor.

  link1..link6 / joint1..joint6: Armstrong, Khatib & Burdick (1986) parameters in the
  standard-DH form of Corke's Robotics Toolbox Puma560 (docs/robot.md). URDF link i is DH
  frame i-1 turned by q_i; every axis is z. Base frame on the mounting surface, z up; at
  q = 0 the upper arm is horizontal along +x and the forearm points up (the "L" pose qz).
  Units: m, kg, kg m^2, rad, rad/s, N m.

  link1: the paper gives no mass and only the axis inertia 0.35 kg m^2. Any mass on the
  axis with axis inertia 0.35 gives the same M(q) and g(q); the two transverse inertias are
  set to 0.35 as well so the tensor satisfies the triangle inequality (PyBullet needs a
  physical inertia).

  Beyond link6 (the tool, all our choice, stated here):
    wrist_ft_sensor  six-axis force wrist, 0.30 kg, sensing frame 56 mm beyond the wrist
                     centre along z6 (PyBullet reads its fixed joint's reaction wrench).
    finger           0.10 kg rod, 100 mm long, along z6.
    finger_cell_x/y  massless-in-spirit carriers (2 g each) of the three mechanically
                     decoupled load cells: prismatic joints finger_load_cell_x/y/z along the
                     finger frame's x, y, z. The simulator makes them springs of stiffness
                     k_s and reads the force from the deflection; the controller's model
                     (Pinocchio) locks them at zero.
    finger_tip       20 g sphere of radius 10 mm: the contact geometry.
    finger_contact   frame at the sphere's far point along the finger axis: the operational
                     point of the controller (contact frame).
-->
<robot name="puma560">
  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>
  <material name="black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.28" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.56"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803" upper="2.792526803" effort="97.6" velocity="1.92"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0.67183" rpy="1.5707963267948966 0 0"/>
      <mass value="10.0"/>
      <inertia ixx="0.35" ixy="0" ixz="0" iyy="0.35" iyz="0" izz="0.35"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.62" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.67183" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.785398163" upper="3.926990817" effort="186.4" velocity="1.51"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.068 0.006 0.2275" rpy="0 0 0"/>
      <mass value="17.4"/>
      <inertia ixx="0.13" ixy="0" ixz="0" iyy="0.524" iyz="0" izz="0.539"/>
    </inertial>
    <visual>
      <origin xyz="0.2159 0 0.2" rpy="0 1.5707963267948966 0"/>
      <geometry><box size="0.1 0.1 0.5"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4318 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.926990817" upper="0.785398163" effort="89.4" velocity="2.40"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0 0.07 0.16415" rpy="-1.5707963267948966 0 0"/>
      <mass value="4.8"/>
      <inertia ixx="0.066" ixy="0" ixz="0" iyy="0.086" iyz="0" izz="0.0125"/>
    </inertial>
    <visual>
      <origin xyz="0.0203 0.2 0.15005" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.45"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.0203 0 0.15005" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.919862177" upper="2.967059728" effort="24.2" velocity="5.34"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.4508" rpy="1.5707963267948966 0 0"/>
      <mass value="0.82"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0013" iyz="0" izz="0.0018"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.4318" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.4318" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745329252" upper="1.745329252" effort="20.1" velocity="5.09"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0003"/>
    </inertial>
  </link>

  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.642575810" upper="4.642575810" effort="21.3" velocity="5.74"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.032" rpy="0 0 0"/>
      <mass value="0.09"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00004"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Six-axis force wrist (the paper's Stanford/Schieneman force wrist). -->
  <joint name="wrist_ft_sensor_joint" type="fixed">
    <parent link="link6"/>
    <child link="wrist_ft_sensor"/>
    <origin xyz="0 0 0.056" rpy="0 0 0"/>
  </joint>
  <link name="wrist_ft_sensor">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00024"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.03"/></geometry>
      <material name="black"/>
    </visual>
  </link>

  <joint name="finger_joint" type="fixed">
    <parent link="wrist_ft_sensor"/>
    <child link="finger"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0000858" ixy="0" ixz="0" iyy="0.0000858" iyz="0" izz="0.000005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <!-- Finger force sensor: three mechanically decoupled load cells (paper, section 6, Fig. 4). -->
  <joint name="finger_load_cell_x" type="prismatic">
    <parent link="finger"/>
    <child link="finger_cell_x"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0"/>
  </joint>
  <link name="finger_cell_x">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>
  <joint name="finger_load_cell_y" type="prismatic">
    <parent link="finger_cell_x"/>
    <child link="finger_cell_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0"/>
  </joint>
  <link name="finger_cell_y">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/>
    </inertial>
  </link>
  <joint name="finger_load_cell_z" type="prismatic">
    <parent link="finger_cell_y"/>
    <child link="finger_tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0"/>
  </joint>
  <link name="finger_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="8e-7" ixy="0" ixz="0" iyy="8e-7" iyz="0" izz="8e-7"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>

  <joint name="finger_contact_joint" type="fixed">
    <parent link="finger_tip"/>
    <child link="finger_contact"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
  </joint>
  <link name="finger_contact"/>
</robot>

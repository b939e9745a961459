<?xml version="1.0"?>
<!--
  ur5.urdf: GENERATED, DO NOT EDIT. Written by
      python -m cosmos_description.generate
  from example-robot-data 6.0.0, file robots/ur_description/urdf/ur5_robot.urdf.
  Source license: BSD (robots/ur_description/README.md; upstream
  https://github.com/ros-industrial/universal_robot/tree/kinetic-devel/ur_description).

  Changes to the packaged file:
  - Removed links, with their joints: world. Removed: the packaged comments.
  - Every moving joint's <dynamics> is neutralised to damping="0.0" friction="0.0"
    (packaged: damping=0.0 friction=0.0): no joint damping or friction, so that a plant
    loading this file is exactly the rigid-body model of the URDF that the controller
    (Pinocchio) also uses. No joint friction model is shipped for this arm (urdf/ur5.yaml:
    friction all zeros).
  - tool0 (the flange frame of the UR controller, z outward) carries the tool; ee_link (x
    outward, with its 1 cm collision box) and base (the UR controller's base frame) are
    kept as packaged.
  - The world link and world_joint (an identity fixed joint above base_link) are removed:
    base_link is the root, R0, as for the PUMA.
  - The gazebo and transmission elements are removed (no geometry, no dynamics).
  - Mounted at tool0: the tool of urdf/puma560.urdf (the same links, joints, masses,
    inertias and geometry: force wrist wrist_ft_sensor, finger, load cells
    finger_load_cell_x/y/z, tip finger_tip, operational point finger_contact), its
    wrist_ft_sensor_joint at the origin of tool0 (the tool's z along the flange's outward
    axis) instead of 0.056 m beyond the PUMA's link6.
  - Meshes keep their package:// URIs (cosmos_description.plant_urdf resolves them to
    files for PyBullet).
  Units: m, kg, kg m^2, rad, rad/s, N m. See docs/robots.md.
-->
<robot name="ur5">
  <material name="grey">
    <color rgba="0.6 0.6 0.6 1" />
  </material>
  <material name="black">
    <color rgba="0.1 0.1 0.1 1" />
  </material>
  <material name="orange">
    <color rgba="0.9 0.5 0.1 1" />
  </material>
  <link name="base_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="4.0" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.00443333156" ixy="0.0" ixz="0.0" iyy="0.00443333156" iyz="0.0" izz="0.0072" />
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link" />
    <child link="shoulder_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.089159" />
    <axis xyz="0 0 1" />
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="shoulder_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/shoulder.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/shoulder.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="3.7" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.010267495893" ixy="0.0" ixz="0.0" iyy="0.010267495893" iyz="0.0" izz="0.00666" />
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link" />
    <child link="upper_arm_link" />
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.13585 0.0" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="upper_arm_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/upperarm.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/upperarm.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="8.393" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.28" />
      <inertia ixx="0.22689067591" ixy="0.0" ixz="0.0" iyy="0.22689067591" iyz="0.0" izz="0.0151074" />
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link" />
    <child link="forearm_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1197 0.425" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="forearm_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/forearm.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="2.275" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.25" />
      <inertia ixx="0.049443313556" ixy="0.0" ixz="0.0" iyy="0.049443313556" iyz="0.0" izz="0.004095" />
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link" />
    <child link="wrist_1_link" />
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.0 0.39225" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_1_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist1.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist1.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="1.219" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942" />
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link" />
    <child link="wrist_2_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.093 0.0" />
    <axis xyz="0 0 1" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_2_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist2.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist2.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="1.219" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.111172755531" ixy="0.0" ixz="0.0" iyy="0.111172755531" iyz="0.0" izz="0.21942" />
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link" />
    <child link="wrist_3_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.09465" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_3_link">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/visual/wrist3.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/ur_description/meshes/ur5/collision/wrist3.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="0.1879" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.0171364731454" ixy="0.0" ixz="0.0" iyy="0.0171364731454" iyz="0.0" izz="0.033822" />
    </inertial>
  </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link" />
    <child link="ee_link" />
    <origin rpy="0.0 0.0 1.57079632679" xyz="0.0 0.0823 0.0" />
  </joint>
  <link name="ee_link">
    <inertial>
      <mass value="0" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
    <collision>
      <geometry>
        <box size="0.01 0.01 0.01" />
      </geometry>
      <origin rpy="0 0 0" xyz="-0.01 0 0" />
    </collision>
  </link>
  <link name="base">
    <inertial>
      <mass value="0" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <origin rpy="0 0 -3.14159265359" xyz="0 0 0" />
    <parent link="base_link" />
    <child link="base" />
  </joint>
  <link name="tool0">
    <inertial>
      <mass value="0" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <origin rpy="-1.57079632679 0 0" xyz="0 0.0823 0" />
    <parent link="wrist_3_link" />
    <child link="tool0" />
  </joint>
  <!-- The tool of urdf/puma560.urdf, mounted at the flange tool0 -->
  <joint name="wrist_ft_sensor_joint" type="fixed">
    <parent link="tool0" />
    <child link="wrist_ft_sensor" />
    <origin xyz="0 0 0" rpy="0 0 0" />
  </joint>
  <link name="wrist_ft_sensor">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0" />
      <mass value="0.3" />
      <inertia ixx="0.00015" ixy="0" ixz="0" iyy="0.00015" iyz="0" izz="0.00024" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.04" length="0.03" />
      </geometry>
      <material name="black" />
    </visual>
  </link>
  <joint name="finger_joint" type="fixed">
    <parent link="wrist_ft_sensor" />
    <child link="finger" />
    <origin xyz="0 0 0.03" rpy="0 0 0" />
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0" />
      <mass value="0.1" />
      <inertia ixx="0.0000858" ixy="0" ixz="0" iyy="0.0000858" iyz="0" izz="0.000005" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.01" length="0.1" />
      </geometry>
      <material name="grey" />
    </visual>
  </link>
  <joint name="finger_load_cell_x" type="prismatic">
    <parent link="finger" />
    <child link="finger_cell_x" />
    <origin xyz="0 0 0.1" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0" />
  </joint>
  <link name="finger_cell_x">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7" />
    </inertial>
  </link>
  <joint name="finger_load_cell_y" type="prismatic">
    <parent link="finger_cell_x" />
    <child link="finger_cell_y" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0" />
  </joint>
  <link name="finger_cell_y">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7" />
    </inertial>
  </link>
  <joint name="finger_load_cell_z" type="prismatic">
    <parent link="finger_cell_y" />
    <child link="finger_tip" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-0.005" upper="0.005" effort="1000" velocity="1.0" />
  </joint>
  <link name="finger_tip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="8e-7" ixy="0" ixz="0" iyy="8e-7" iyz="0" izz="8e-7" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.01" />
      </geometry>
      <material name="orange" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.01" />
      </geometry>
    </collision>
  </link>
  <joint name="finger_contact_joint" type="fixed">
    <parent link="finger_tip" />
    <child link="finger_contact" />
    <origin xyz="0 0 0.01" rpy="0 0 0" />
  </joint>
  <link name="finger_contact" />
</robot>

<?xml version="1.0"?>
<!--
  panda.urdf: GENERATED, DO NOT EDIT. Written by
      python -m cosmos_description.generate
  from example-robot-data 6.0.0, file robots/panda_description/urdf/panda.urdf.
  Source license: Apache-2.0 (robots/panda_description/LICENSE; README.md there: upstream
  https://github.com/frankaemika/franka_ros/tree/noetic-devel/franka_description).

  Changes to the packaged file:
  - Removed links, with their joints: panda_hand, panda_hand_tcp, panda_leftfinger,
    panda_rightfinger. Removed: the packaged comments.
  - Every moving joint's <dynamics> is neutralised to damping="0.0" friction="0.0"
    (packaged: D=1 K=7000 damping=0.003 friction=0.0 mu_coulomb=0 mu_viscous=16): no joint
    damping or friction, so that a plant loading this file is exactly the rigid-body model
    of the URDF that the controller (Pinocchio) also uses. No joint friction model is
    shipped for this arm (urdf/panda.yaml: friction all zeros).
  - panda_link8 (the flange, 0.107 m beyond panda_link7 along its z) is kept; its massless
    inertial is as packaged.
  - Mounted at panda_link8: the tool of urdf/puma560.urdf (the same links, joints, masses,
    inertias and geometry: force wrist wrist_ft_sensor, finger, load cells
    finger_load_cell_x/y/z, tip finger_tip, operational point finger_contact), its
    wrist_ft_sensor_joint at the origin of panda_link8 (the tool's z along the flange's
    outward axis) instead of 0.056 m beyond the PUMA's link6.
  - Meshes keep their package:// URIs (cosmos_description.plant_urdf resolves them to
    files for PyBullet).
  Units: m, kg, kg m^2, rad, rad/s, N m. See docs/robots.md.
-->
<robot name="panda">
  <material name="grey">
    <color rgba="0.6 0.6 0.6 1" />
  </material>
  <material name="black">
    <color rgba="0.1 0.1 0.1 1" />
  </material>
  <material name="orange">
    <color rgba="0.9 0.5 0.1 1" />
  </material>
  <link name="panda_link0">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link0.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link0.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.041018 -0.00014 0.049974" />
      <mass value="0.629769" />
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285" />
    </inertial>
  </link>
  <link name="panda_link1">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link1.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link1.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="0.003875 0.002081 -0.04762" />
      <mass value="4.970684" />
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117" />
    </inertial>
  </link>
  <joint name="panda_joint1" type="revolute">
    <origin rpy="0 0 0" xyz="0 0 0.333" />
    <parent link="panda_link0" />
    <child link="panda_link1" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link2">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link2.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link2.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-0.003141 -0.02872  0.003495" />
      <mass value="0.646926" />
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995" />
    </inertial>
  </link>
  <joint name="panda_joint2" type="revolute">
    <origin rpy="-1.5707963267948966 0 0" xyz="0 0 0" />
    <parent link="panda_link1" />
    <child link="panda_link2" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-1.7628" upper="1.7628" velocity="2.175" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-1.7628" soft_upper_limit="1.7628" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link3">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link3.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link3.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="2.7518e-02 3.9252e-02 -6.6502e-02" />
      <mass value="3.228604" />
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083" />
    </inertial>
  </link>
  <joint name="panda_joint3" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0 -0.316 0" />
    <parent link="panda_link2" />
    <child link="panda_link3" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link4">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link4.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link4.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-5.317e-02 1.04419e-01 2.7454e-02" />
      <mass value="3.587895" />
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323" />
    </inertial>
  </link>
  <joint name="panda_joint4" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0.0825 0 0" />
    <parent link="panda_link3" />
    <child link="panda_link4" />
    <axis xyz="0 0 1" />
    <limit effort="87.0" lower="-3.0718" upper="-0.0698" velocity="2.175" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-3.0718" soft_upper_limit="-0.0698" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link5">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link5.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link5.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="-1.1953e-02 4.1065e-02 -3.8437e-02" />
      <mass value="1.225946" />
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627" />
    </inertial>
  </link>
  <joint name="panda_joint5" type="revolute">
    <origin rpy="-1.5707963267948966 0 0" xyz="-0.0825 0.384 0" />
    <parent link="panda_link4" />
    <child link="panda_link5" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link6">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link6.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link6.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="6.0149e-02 -1.4117e-02 -1.0517e-02" />
      <mass value="1.666555" />
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433" />
    </inertial>
  </link>
  <joint name="panda_joint6" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0 0 0" />
    <parent link="panda_link5" />
    <child link="panda_link6" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="-0.0175" upper="3.7525" velocity="2.61" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-0.0175" soft_upper_limit="3.7525" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link7">
    <visual>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/visual/link7.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="package://example-robot-data/robots/panda_description/meshes/collision/link7.stl" />
      </geometry>
    </collision>
    <inertial>
      <origin rpy="0 0 0" xyz="1.0517e-02 -4.252e-03 6.1597e-02" />
      <mass value="0.735522" />
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815" />
    </inertial>
  </link>
  <joint name="panda_joint7" type="revolute">
    <origin rpy="1.5707963267948966 0 0" xyz="0.088 0 0" />
    <parent link="panda_link6" />
    <child link="panda_link7" />
    <axis xyz="0 0 1" />
    <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61" />
    <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="panda_link8">
    <inertial>
      <mass value="0" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="panda_joint8" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0.107" />
    <parent link="panda_link7" />
    <child link="panda_link8" />
  </joint>
  <!-- The tool of urdf/puma560.urdf, mounted at the flange panda_link8 -->
  <joint name="wrist_ft_sensor_joint" type="fixed">
    <parent link="panda_link8" />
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

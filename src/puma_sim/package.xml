<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>puma_sim</name>
  <version>0.1.0</version>
  <description>
    The plant: a torque-controlled PUMA 560 in PyBullet with the Stanford finger force
    sensor (three flexible load cells, paper section 6), a six-axis force wrist, optional
    joint friction (Coulomb, viscous, static breakaway) and a configurable environment
    (table, inclined plane, cylinder). The robot's facts come from cosmos_description.
    The simulation (config, simulation) and the drive's safety rule (drive) are plain
    Python (numpy, pybullet; numpy and cosmos_control.safety); puma_sim_node wraps them as
    a ROS 2 node.
  </description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>cosmos_control</exec_depend>
  <exec_depend>cosmos_description</exec_depend>
  <exec_depend>cosmos_nodes</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- pybullet and pin (Pinocchio, tests only) come from PyPI (scripts/requirements.txt). -->

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

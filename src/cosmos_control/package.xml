<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_control</name>
  <version>0.1.0</version>
  <description>The COSMOS hybrid motion/force controller of Khatib and Burdick as a numpy and Pinocchio library without ROS: task specification matrices, operational-space dynamic coefficients, the unified motion, force and impact control laws split into position and orientation servos, force-loop gain design, inverse kinematics, task validation, force-sensor processing and the safe hold.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS ROS 2 maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>pinocchio</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>cosmos_description</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

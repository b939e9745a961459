<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_description</name>
  <version>0.1.0</version>
  <description>The robot COSMOS controls: its URDF (the top-level urdf/) and its robot configuration, the facts a URDF cannot state (home pose, load-cell joints, contact and sensor frames, sensor stiffness, joint friction), which every other package asks for here.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>pinocchio</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_bringup</name>
  <version>0.1.0</version>
  <description>Starts the COSMOS graph as a launch file would (each node with ros2 run and the parameter files of the top-level config/, which it installs; the bringup command), and owns the whole-graph tests of the top-level test/ directory.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>cosmos_cli</exec_depend>
  <exec_depend>cosmos_commander</exec_depend>
  <exec_depend>cosmos_nodes</exec_depend>
  <exec_depend>puma_sim</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>cosmos_control</test_depend>
  <test_depend>cosmos_description</test_depend>
  <test_depend>cosmos_interfaces</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

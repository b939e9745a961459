<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_experiments</name>
  <version>0.1.0</version>
  <description>The experiments of Khatib and Burdick's section 6 (zero force, impact, sliding, step response) and their extensions, run on the real graph as a user drives it, with their metrics, plots, MCAP recordings and the demo that runs them all.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>cosmos_bringup</exec_depend>
  <exec_depend>cosmos_commander</exec_depend>
  <exec_depend>cosmos_control</exec_depend>
  <exec_depend>cosmos_description</exec_depend>
  <exec_depend>cosmos_interfaces</exec_depend>
  <exec_depend>cosmos_nodes</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_benchmark</name>
  <version>0.1.0</version>
  <description>The benchmark behind scripts/benchmark: what the control library costs against a straightforward reference, and what the graph achieves in lockstep and in real time against a bare rclpy chain of the same shape, measured as ratios inside one run.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>cosmos_bringup</exec_depend>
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

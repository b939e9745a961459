<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_commander</name>
  <version>0.1.0</version>
  <description>The client API user programs import to drive a running COSMOS graph (in the role of nav2_simple_commander): building task specifications, publishing them and waiting for the dynamics node's decision, an Observer that records the graph's topics by simulated time, and the task_spec command.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>cosmos_interfaces</exec_depend>
  <exec_depend>cosmos_control</exec_depend>
  <exec_depend>cosmos_description</exec_depend>
  <exec_depend>cosmos_nodes</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-rich</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

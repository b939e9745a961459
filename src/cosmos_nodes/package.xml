<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_nodes</name>
  <version>0.1.0</version>
  <description>The COSMOS processors as rclpy nodes (dynamics, the high-level processor; position_servo and orientation_servo, the low-level servos; force_sensor, the sensor processing) with the graph's contract they share: topics, QoS, lockstep ticks, parameters, diagnostics.</description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS ROS 2 maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>cosmos_interfaces</exec_depend>
  <exec_depend>cosmos_control</exec_depend>
  <exec_depend>cosmos_description</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

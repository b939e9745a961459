<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cosmos_cli</name>
  <version>0.1.0</version>
  <description>
    A `ros2` command for workspaces built on the PyPI ROS 2 wheels, which do not ship ros2cli.
    When ros2cli is importable it is run unchanged; otherwise a minimal stand-in provides
    only `ros2 run`, with the behaviour of ros2cli's run verb.
  </description>
  <maintainer email="maintainers@cosmos-control.org">COSMOS maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

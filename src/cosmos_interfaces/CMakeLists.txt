cmake_minimum_required(VERSION 3.8)
project(cosmos_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# Gains.msg comes first: TaskSpec.msg uses it.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Gains.msg"
  "msg/TaskSpec.msg"
  "msg/DynamicCoefficients.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

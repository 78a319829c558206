# TFMessage for the default environment (scripts/setup.sh builds this only where the ament
# index has no tf2_msgs). Jazzy's tf2_msgs also has TF2Error, FrameGraph and LookupTransform,
# which only tf2_ros uses (not available here); TFMessage is what /tf and /tf_static carry.
cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()

cmake_minimum_required(VERSION 3.8)
project(mmir_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/GaitCommand.msg"
  "msg/GaitState.msg"
  "msg/ModulePoses.msg"
  "msg/LinkStatus.msg"
  "msg/Heading.msg"
  "msg/SlipEstimate.msg"
  "msg/NavigatorState.msg"
  "msg/GaitAdapterState.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

# No ament_lint_auto here: it is not on PyPI. Python tests in test/ are run by
# pytest from the repository root (make test); ruff is the linter.

ament_package()

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_common</name>
  <version>0.1.0</version>
  <description>What the MMIR nodes share: their parameters as data (name, default, unit, meaning), declaring them with descriptions (read-only unless applied while running), QoS overrides and sensor-data QoS, /diagnostics statuses named after the node, and the main loop that runs a node (clean stop on Ctrl-C or shutdown, exit 2 on a bad parameter).</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

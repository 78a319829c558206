<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_driver</name>
  <version>0.1.0</version>
  <description>Hardware driver of the MMIR inchworm robot: the Cortex-M4 link over Wi-Fi/UDP or serial, and its protocol. Needs no simulator.</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>mmir_common</exec_depend>
  <exec_depend>mmir_robot</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>mmir_msgs</exec_depend>
  <exec_depend>mmir_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_robot</name>
  <version>0.1.0</version>
  <description>The contract both MMIR backends (simulator and hardware driver) keep: the topic set with frames and QoS, odometry from crank and gyro, the command mapping from curve tables, the command timeout, rate division, the shared parameters, slider-crank kinematics, geometry helpers and the mmir-trajectory-v1 run format. rclpy and message packages only: no simulator.</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>mmir_common</exec_depend>
  <exec_depend>mmir_description</exec_depend>
  <exec_depend>mmir_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_bringup</name>
  <version>0.1.0</version>
  <description>Launch files of the MMIR stack, the sim/hardware backend switch and the live view (viz:=true: the Foxglove bridge).</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>mmir_description</exec_depend>
  <exec_depend>mmir_driver</exec_depend>
  <exec_depend>mmir_common</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- Not mmir_sim: a computer that drives the robot installs no simulator. backend:=sim
       runs it where it is installed and says so in one line where it is not. -->
  <exec_depend>mmir_teleop</exec_depend>
  <exec_depend>mmir_ahrs</exec_depend>
  <!-- viz:=true: the Foxglove bridge -->
  <exec_depend>mmir_viz</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

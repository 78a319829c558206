<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_description</name>
  <version>0.1.0</version>
  <description>Robot description of the MMIR inchworm robot: physical parameters, URDF, frames.</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- mmir_description.state_publisher (robot_state_publisher's topics from any node) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>mmir_common</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <!-- description.launch.py (full ROS 2 install) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <!-- yourdfpy, mujoco: pip (no rosdep key), docker/requirements-pip.txt -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

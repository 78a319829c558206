<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_bag</name>
  <version>0.1.0</version>
  <description>Recording MMIR runs as rosbag2 (MCAP) bags and reading bags and trajectory CSV files back.</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>mmir_robot</exec_depend>
  <exec_depend>mmir_common</exec_depend>
  <exec_depend>mmir_msgtypes</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>mmir_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- rosbags, mcap, mcap-ros2-support: pip (no rosdep key), docker/requirements-pip.txt -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

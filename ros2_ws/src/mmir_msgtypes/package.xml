<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mmir_msgtypes</name>
  <version>0.1.0</version>
  <description>ROS message types known by name (pkg/msg/Name): their full definitions (the Jazzy type store plus the installed packages' .msg files) and their Python classes, for the tools that handle any topic (the bag recorder and player, the Foxglove bridge). No simulator, no node.</description>
  <maintainer email="maintainers@mmir-robot.org">MMIR maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <!-- rosbags: pip (no rosdep key), docker/requirements-pip.txt -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>mmir_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

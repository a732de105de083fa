<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ampsphere_ros</name>
  <version>0.1.0</version>
  <description>ROS glue shared by the ampsphere node packages: parameter specs and their ROS declaration, the sim-time clock and executors, on-demand readers, QoS profiles.</description>
  <maintainer email="dev@ampsphere.invalid">ampsphere developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ampsphere_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the ampsphere graph and the ampsphere command-line tool.</description>
  <maintainer email="dev@ampsphere.invalid">ampsphere developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosidl_adapter</exec_depend>
  <exec_depend>ampsphere_msgs</exec_depend>
  <exec_depend>ampsphere_ros</exec_depend>
  <exec_depend>ampsphere_sim</exec_depend>
  <exec_depend>ampsphere_control</exec_depend>
  <exec_depend>ampsphere_bag</exec_depend>
  <exec_depend>ampsphere_view</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosidl_parser</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- launch/ampsphere.launch.py, for users with a full ROS install (not needed by ./ampsphere) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

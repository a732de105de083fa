<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ampsphere_view</name>
  <version>0.1.0</version>
  <description>See the robot: a Foxglove WebSocket view of the graph (3D scene, transforms, every topic relayed, teleop), the scene of a recorded bag, and the onboard camera.</description>
  <maintainer email="dev@ampsphere.invalid">ampsphere developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>ampsphere_msgs</exec_depend>
  <exec_depend>ampsphere_ros</exec_depend>
  <exec_depend>ampsphere_sim</exec_depend>
  <exec_depend>ampsphere_bag</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- foxglove-sdk has no rosdep key: pinned in requirements.txt -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>

"""ROS glue shared by the nodes of ampsphere_control (imports rclpy, like *_node modules)."""

"""ROS glue of the bag tools (imports rclpy, like the *_node modules)."""

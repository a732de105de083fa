"""ROS glue of the view (imports rclpy)."""

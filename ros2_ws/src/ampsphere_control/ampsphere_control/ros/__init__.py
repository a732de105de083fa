"""The PID nodes' shared base (imports rclpy); the glue every node shares is ampsphere_ros."""

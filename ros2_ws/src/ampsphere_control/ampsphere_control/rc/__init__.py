"""RF receiver, channel calibration, brushed-motor ESC and camera servo cores (no rclpy)."""

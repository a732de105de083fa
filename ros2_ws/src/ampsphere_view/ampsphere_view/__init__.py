"""See the robot: Foxglove view, bag scenes and the onboard camera (pure cores + thin nodes)."""

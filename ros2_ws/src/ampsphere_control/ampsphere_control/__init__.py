"""RF receiver and ESC emulator, roll and spin PID nodes, and the pilot transmitter (teleop)."""

"""Project-wide defaults shared by the transmitter (teleop) and the receiver.

Defined once here so the pilot's transmitter and the receiver it is bound to agree out of the
box.
"""

DEFAULT_TRANSMITTER_ID = 0x5A17  # [-] 23063; teleop's id and the receiver's bound id
DEFAULT_FRAME_RATE_HZ = 70.0  # [Hz] S.BUS-like frame period of about 14 ms
DEFAULT_FAILSAFE_TIMEOUT = 1.0  # [s] like ArduPilot's RC_FS_TIMEOUT
DEFAULT_OVERRIDE_TIMEOUT = 0.5  # [s] like ArduPilot's RC_OVERRIDE_TIME (which defaults to 3 s)
DEFAULT_CONTROL_RANGE = 500.0  # [m] control signal transmitting distance (paper Table 1)
DEFAULT_VIDEO_RANGE = 60.0  # [m] camera signal transmitting distance (paper Table 1)
DEFAULT_SUPPLY_VOLTAGE = 24.0  # [V] lithium battery (paper Section 2.3)

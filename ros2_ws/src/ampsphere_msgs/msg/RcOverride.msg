# Channel overrides from an autopilot (the roll and spin PID nodes) to the receiver,
# in the spirit of MAVLink's RC_CHANNELS_OVERRIDE. Array index 0 is CH1.
# Overrides only take effect in AUTO mode, only while fresh, and only on CH1 and CH2.

# Special values of a channel entry.
uint16 RELEASE=0        # give the channel back to the pilot
uint16 NO_CHANGE=65535  # leave this channel's current override as it is

std_msgs/Header header

# Pulse width per channel [us] (1000 to 2000), or RELEASE, or NO_CHANGE.
uint16[9] channels_us

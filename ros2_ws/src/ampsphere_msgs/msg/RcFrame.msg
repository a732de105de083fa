# One radio frame from a pilot's RF transmitter (paper Section 2.3, a Futaba T9CHP-like
# 9-channel set), as an S.BUS-like receiver decodes it.
#
# Channel map (see the README): CH1 roll ESC, CH2 spin ESC, CH3 camera pan servo,
# CH5 mode switch (MANUAL / AUTO); the other channels are decoded and reported only.
# Array index 0 is CH1.

# stamp: when the transmitter sent the frame. Informational only: a receiver never
# rejects a frame because of its stamp.
std_msgs/Header header

# Identity of the transmitter. A receiver only accepts frames from the id it is bound to.
uint32 transmitter_id

# Frame counter, incremented by one per frame; wraps around from 2^32 - 1 to 0.
# A receiver rejects a frame whose sequence is not newer than the last accepted one.
uint32 sequence

# Pulse width of each channel [us]: 1000 to 2000 nominal, 1500 at centre.
# Receivers reject the whole frame when any pulse is outside 800 to 2200 us.
uint16[9] channels_us

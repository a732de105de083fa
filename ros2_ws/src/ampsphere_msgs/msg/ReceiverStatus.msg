# State of the RF receiver and its channel outputs, published continuously (>= 10 Hz).

uint8 MODE_MANUAL=0  # pilot's sticks drive the outputs
uint8 MODE_AUTO=1    # CH1 / CH2 driven by fresh autopilot overrides

std_msgs/Header header

bool link_ok                      # an accepted frame arrived within the failsafe timeout
bool failsafe                     # failsafe outputs are active (no accepted frame for failsafe_timeout)
uint8 mode                        # MODE_MANUAL or MODE_AUTO (the mode in effect)
bool auto_engaged                 # the mode switch asks for AUTO and AUTO is allowed
bool override_active              # at least one fresh override is applied to an output
bool video_link_ok                # camera video link in range (60 m by default)
float32 distance_to_transmitter   # [m] horizontal distance of the robot from the transmitter

uint32 bound_transmitter_id       # the only transmitter id whose frames count
float32 frame_rate_hz             # [Hz] rate of accepted frames, averaged over about 1 s

uint32 frames_accepted
uint32 frames_rejected            # sum of the rejected_* counts below
uint32 rejected_foreign_transmitter
uint32 rejected_pulse_out_of_range
uint32 rejected_stale_sequence
uint32 rejected_non_finite
uint32 rejected_malformed
uint32 frames_lost_out_of_range   # frames dropped because the transmitter is beyond control range
uint32 failsafe_events            # number of times failsafe was entered

uint16[9] inputs_us               # [us] last accepted pilot pulses, CH1 first
uint16[9] outputs_us              # [us] what each output drives now (after overrides / failsafe)

# Rejected inputs besides frames, by reason (issue 16), counted since start. Overrides: from the
# loop nodes or anyone on rc/override; robot states: from anyone on state (the receiver reads
# x, y and battery_voltage; a rejected state is ignored, the last good one stays in use).
uint32 overrides_accepted
uint32 overrides_ignored_not_auto           # valid, but AUTO is not engaged
uint32 overrides_rejected                   # sum of the override_rejected_* counts below
uint32 override_rejected_pulse_out_of_range # a pulse outside 800 to 2200 us (not RELEASE / NO_CHANGE)
uint32 override_rejected_non_finite
uint32 override_rejected_malformed
uint32 states_rejected_non_finite           # x, y or battery_voltage NaN or inf
uint32 states_rejected_out_of_range         # beyond the plausible bounds (docs/inputs.md)

# [s] since the receiver took each channel's last override (a value or RELEASE; NO_CHANGE does
# not count), on its own clock, the one that stamps this message (inf: none since AUTO
# engaged). A value younger than override_timeout drives its output; whether an output is
# overridden now is outputs_us against inputs_us (and override_active).
float32[9] override_age_s

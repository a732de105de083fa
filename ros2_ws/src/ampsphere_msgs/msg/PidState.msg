# Internal state of a PID loop (roll: speed, spin: heading), published for tuning.

std_msgs/Header header

bool active          # the loop drives its override (AUTO engaged)
float64 setpoint     # [m/s] speed or [rad] heading
float64 measurement  # same unit as setpoint
float64 error        # setpoint - measurement (angles wrapped to [-pi, pi))
float64 p            # proportional term, in output units
float64 i            # integral term, in output units
float64 d            # derivative term (on measurement, low-pass filtered), in output units
float64 ff           # feed-forward term, in output units
float64 output       # output after limits, normalised stick position in [-1, 1]
bool saturated       # the output hit a limit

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
string gain_set      # gain set in use: 'water' or 'land' (roll loop, scheduled by RobotState.medium); '' for a loop with one set

# Bad input, by reason (issue 16), counted since start; the node goes on with what it had.
bool held                              # the newest robot state is bad: override released, PID reset
uint32 states_rejected_non_finite      # a field the loop reads is NaN or inf (roll: speed; spin: psi, psi_dot, alpha_r_dot, battery_voltage)
uint32 states_rejected_out_of_range    # such a field beyond its plausible bound (docs/inputs.md)
uint32 setpoints_rejected_non_finite   # setpoint/speed or setpoint/heading NaN or inf: ignored
uint32 setpoints_clamped               # speed setpoint beyond +-2 m/s: clamped
uint32 cmd_vel_rejected_non_finite     # any cmd_vel component NaN or inf: ignored
uint32 cmd_vel_clamped                 # linear.x beyond +-2 m/s or angular.z beyond +-10 rad/s: clamped
uint32 status_pulses_clamped           # receiver/status outputs_us of the loop's channel outside 800-2200 us

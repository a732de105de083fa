# Roll loop (PID1) with the LAND set everywhere: roll_pid.yaml already switches to its land_*
# set by state.medium (gain scheduling); this file also puts the land gains in the water slot,
# so that the land set runs whatever the medium (--params-file .../roll_pid_land.yaml).
# Method (docs/control.md Section 3a): the land plant from stick to speed, identified from an
# open-loop step of 0.5 stick, is a lightly damped second order (gain K = 0.60 m/s per stick,
# period 2.0 s, omega_n = 3.16 rad/s, damping ratio 0.10: the pendulum rocks). A feed-forward
# or proportional step rings it (the open-loop step overshoots 70 %), so kff = kp = 0 and the
# integrator alone drives it, with ki = 0.5 below zeta omega_n / K = 0.53 (a 6 dB gain margin
# at the resonance): a first-order closed loop of time constant 1 / (K ki) = 3.3 s.
# 0 -> 0.3 m/s on land: overshoot 1.1 %, within +-0.03 m/s 9.3 s after the step.
/**:
  ros__parameters:
    kp: 0.0  # [output/unit] proportional gain (output per unit of error)
    ki: 0.5  # [output/(unit s)] integral gain
    kd: 0.0  # [output s/unit] derivative gain, on the measurement
    kff: 0.0  # [output/unit] feed-forward gain: output += kff * setpoint
    u_min: -1.0  # [output] lower output limit
    u_max: 1.0  # [output] upper output limit
    i_min: -1.0  # [output] lower limit of the integral term
    i_max: 1.0  # [output] upper limit of the integral term
    d_filter_tau: 0.2  # [s] derivative low-pass time constant; 0 disables it
    anti_windup: 'conditional'  # [-] 'conditional' or 'back_calculation'
    kt: 1.0  # [1/s] back-calculation tracking gain (anti_windup back_calculation)
    angle_wrap: false  # [-] wrap the error to [-pi, pi) (heading loops)
    # [-] +1 or -1: sign from the PID output to the stick (pulse = 1500 + 500 * sign * u)
    output_sign: 1
    rate_hz: 20.0  # [Hz] rate at which the node steps the loop
    # Land set (gain scheduling by state.medium, docs/control.md Section 3b): integral only,
    # ki 0.5 under the land plant's rocking mode (roll_pid_land.yaml's tuning).
    land_kp: 0.0  # [output/unit] land set: proportional gain (output per unit of error)
    land_ki: 0.5  # [output/(unit s)] land set: integral gain
    land_kd: 0.0  # [output s/unit] land set: derivative gain, on the measurement
    land_kff: 0.0  # [output/unit] land set: feed-forward gain: output += kff * setpoint
    land_i_min: -1.0  # [output] land set: lower limit of the integral term
    land_i_max: 1.0  # [output] land set: upper limit of the integral term
    # [-] choose the gain set by state.medium each tick (false: the water set always)
    gain_schedule: true
    # [-] 'land' or 'water': the set on the shore (wet and touching the ground)
    shore_gains: 'land'

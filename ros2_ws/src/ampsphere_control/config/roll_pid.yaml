# Roll loop (PID1, paper Fig. 4): speed setpoint [m/s] vs measured speed -> CH1 override.
# Output u is a normalised stick in [-1, 1]; pulse = 1500 + 500 * output_sign * u.
# Gains tuned on the physics (ampsphere_bringup.closed_loop, docs/control.md): kff = 2 is the
# feed-forward, the PI the rest; 0 -> 0.3 m/s on water: rise 3.7 s, settled within +-0.03 m/s
# in 4.3 s with the shipped calibration (1.4 s and 2.0 s when tuned, before the rotors' inertia). These are the water set; on land (and the shore) the loop
# switches to the land_* set below, bumplessly (gain scheduling by state.medium).
/**:
  ros__parameters:
    kp: 3.0  # [output/unit] proportional gain (output per unit of error)
    ki: 1.5  # [output/(unit s)] integral gain
    kd: 0.0  # [output s/unit] derivative gain, on the measurement
    kff: 2.0  # [output/unit] feed-forward gain: output += kff * setpoint
    u_min: -1.0  # [output] lower output limit
    u_max: 1.0  # [output] upper output limit
    i_min: -0.6  # [output] lower limit of the integral term
    i_max: 0.6  # [output] upper limit of the integral term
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

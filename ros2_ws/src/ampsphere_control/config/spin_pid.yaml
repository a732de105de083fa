# Spin loop (PID2, paper Fig. 4): heading setpoint [rad] vs measured yaw -> CH2 override.
# The rotator acts as a reaction wheel: the robot yaws against its acceleration, so a positive
# spin voltage turns psi negative and output_sign is -1. On land pivot friction holds the
# heading once the rotator stops accelerating; the integral stores the rotator speed of the
# turn, the derivative brakes. 90 deg on land from rest: within 5 deg in 1.3 s, no overshoot
# (docs/control.md). kff stays 0 (a feed-forward on an absolute heading has no meaning).
/**:
  ros__parameters:
    kp: 1.2  # [output/unit] proportional gain (output per unit of error)
    ki: 0.7  # [output/(unit s)] integral gain
    kd: 0.45  # [output s/unit] derivative gain, on the measurement
    kff: 0.0  # [output/unit] feed-forward gain: output += kff * setpoint
    u_min: -1.0  # [output] lower output limit
    u_max: 1.0  # [output] upper output limit
    i_min: -0.5  # [output] lower limit of the integral term
    i_max: 0.5  # [output] upper limit of the integral term
    d_filter_tau: 0.05  # [s] derivative low-pass time constant; 0 disables it
    anti_windup: 'conditional'  # [-] 'conditional' or 'back_calculation'
    kt: 1.0  # [1/s] back-calculation tracking gain (anti_windup back_calculation)
    angle_wrap: true  # [-] wrap the error to [-pi, pi) (heading loops)
    # [-] +1 or -1: sign from the PID output to the stick (pulse = 1500 + 500 * sign * u)
    output_sign: -1
    rate_hz: 20.0  # [Hz] rate at which the node steps the loop

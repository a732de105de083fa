# Spin loop (PID2, paper Fig. 4): heading setpoint [rad] vs measured yaw -> CH2 override.
# The rotator acts as a reaction wheel: the robot yaws against its acceleration, so a positive
# spin voltage turns psi negative and output_sign is -1. Output = rotator hold + P + D
# (docs/control.md): the hold is the stick that keeps the rotator at its momentum-neutral
# speed (alpha_r_dot + yaw_inertia_ratio * psi_dot, from state); it follows the momentum while
# the robot turns and is kept (and bled) while it stands, so P is a rotator offset, i.e. a yaw
# rate, and nothing winds up inside the pivot friction's dead band. D acts on state.psi_dot.
# ki = 0: an integrator on the heading error would wind the rotator up against the friction
# and stall short of the setpoint. 90 deg on land from rest, with the graph's delays too:
# within 5 deg in 0.9-1.4 s, final error below 1 deg. kff stays 0.
/**:
  ros__parameters:
    kp: 1.1  # [output/unit] proportional gain (output per unit of error)
    ki: 0.0  # [output/(unit s)] integral gain
    kd: 0.5  # [output s/unit] derivative gain, on the measurement
    kff: 0.0  # [output/unit] feed-forward gain: output += kff * setpoint
    u_min: -1.0  # [output] lower output limit
    u_max: 1.0  # [output] upper output limit
    i_min: -0.5  # [output] lower limit of the integral term
    i_max: 0.5  # [output] upper limit of the integral term
    d_filter_tau: 0.0  # [s] derivative low-pass time constant; 0 disables it
    anti_windup: 'conditional'  # [-] 'conditional' or 'back_calculation'
    kt: 1.0  # [1/s] back-calculation tracking gain (anti_windup back_calculation)
    angle_wrap: true  # [-] wrap the error to [-pi, pi) (heading loops)
    # [-] +1 or -1: sign from the PID output to the stick (pulse = 1500 + 500 * sign * u)
    output_sign: -1
    rate_hz: 20.0  # [Hz] rate at which the node steps the loop
    # Rotator hold: the stick that keeps the rotator at its momentum-neutral speed.
    # Voltage per rad/s of rotator speed: the spin motor's back-EMF at the rotator
    # (spin_gear * spin_k_t = 20 * 0.02); 0 disables the hold.
    rotator_emf: 0.4  # [V s/rad] back-EMF at the rotator; 0 disables the rotator hold
    # Spin ESC deadband as a stick (esc deadband_us / 500 us), added to the hold stick.
    rotator_deadband: 0.04  # [stick] spin ESC deadband as a stick
    # (Yaw inertia of shell, IDU and rotator) / rotator inertia: the momentum-neutral rotator
    # speed is alpha_r_dot + yaw_inertia_ratio * psi_dot.
    yaw_inertia_ratio: 9.6  # [-] yaw inertia over rotator inertia
    # Above this yaw rate the robot counts as turning: the hold follows the momentum (and ki
    # integrates); below it the hold is kept and bled.
    moving_rate: 0.01  # [rad/s] yaw rate above which the robot counts as turning
    # Bleed of the hold towards 0 while the robot is not turning: dumps rotator momentum
    # through the pivot friction, below its breakaway, on land; 0 disables it.
    momentum_bleed: 0.05  # [stick/s] hold bleed rate while not turning
    # Added in the error's direction while |error| > breakaway_band, so that a small error
    # still overcomes the pivot friction; switching off inside the band brakes. 0 disables it.
    breakaway_offset: 0.05  # [stick] stiction offset outside breakaway_band
    breakaway_band: 0.0175  # [rad] heading error band without breakaway_offset (1 deg)

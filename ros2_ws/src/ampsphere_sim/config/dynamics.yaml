# Dynamics node (ampsphere_sim dynamics): the physics of the robot.
# Model parameters are `model.<name>` (see `ampsphere simulate --list-params`); by default
# they come from the shipped calibrated set.
/**:
  ros__parameters:
    medium: water            # [-] 'water' or 'land' (changeable at run time)
    physics_dt: 0.001        # [s] physics step (RK4); real-time loop at 1 / physics_dt = 1 kHz
    publish_rate_hz: 100.0   # [Hz] state, odom, imu, joint_states
    battery_rate_hz: 5.0     # [Hz] battery
    diagnostics_rate_hz: 1.0 # [Hz] /diagnostics
    clock_mode: realtime     # [-] 'realtime' (wall clock) or 'fast' (publishes /clock)
    speed: 0.0               # [x] fast mode: sim / wall time; 0 = as fast as possible, lockstep
    clock_period: 0.01       # [s] fast mode: simulated time between /clock ticks
    lockstep_timeout: 0.5    # [s] fast lockstep: wall wait for a tick's ESC states
    esc_timeout: 0.5         # [s] an ESC voltage older than this is taken as 0 V
    startup_timeout: 20.0    # [s] fast lockstep: hold /clock at start until the receiver answers
    start_paused: false      # [-] start with the simulation paused
    initial_x: 0.0           # [m] start position, east
    initial_y: 0.0           # [m] start position, north
    initial_yaw: 0.0         # [rad] start heading (ENU yaw)
    model_params_file: ''    # [-] model parameter YAML ('' = shipped calibrated defaults)

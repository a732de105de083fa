# Dynamics node (ampsphere_sim dynamics): the physics of the robot.
# Model parameters are `model.<name>` (see `ampsphere simulate --list-params`); by default
# they come from the shipped calibrated set. Ranges: `ros2 param describe` (or
# ampsphere_sim/dynamics_params.py); a value out of range stops the node with one line.
/**:
  ros__parameters:
    world: ''                # [-] a shipped world (flat_land, calm_water, beach, ramps, waves,
                             #     river) or a world YAML path; '' = the world of medium
    medium: water            # [-] with world '': water (calm_water) or land (flat_land)
    physics_dt: 0.001        # [s] physics step (RK4); real-time loop at 1 / physics_dt = 1 kHz
    publish_rate_hz: 100.0   # [Hz] state (and the most any output is published at)
    odom_rate_hz: 100.0      # [Hz] odom
    imu_rate_hz: 100.0       # [Hz] imu
    joint_states_rate_hz: 100.0  # [Hz] joint_states
    fast_sensor_rate_hz: 20.0    # [Hz] fast mode: odom, imu, joint_states at most this (sim time)
    state_throttle_rate_hz: 50.0  # [Hz] fast mode: state also on state_throttle at most this (wall)
    battery_rate_hz: 5.0     # [Hz] battery
    diagnostics_rate_hz: 1.0 # [Hz] /diagnostics
    clock_mode: realtime     # [-] 'realtime' (wall clock) or 'fast' (publishes /clock)
    speed: 0.0               # [x] fast mode: sim / wall time; 0 = as fast as possible, lockstep
    clock_period: 0.01       # [s] fast mode: sim time between /clock ticks (0.02: faster)
    lockstep_pipeline: true  # [-] fast lockstep: step with the previous tick's ESC states
    lockstep_timeout: 0.5    # [s] fast lockstep: wall wait for a tick's ESC states
    esc_timeout: 0.5         # [s] an ESC state older than this is neutral, 0 V (0.1-2 s)
    startup_timeout: 20.0    # [s] fast lockstep: hold /clock at start until the receiver answers
    realtime_priority: 20    # [-] real time: SCHED_FIFO priority of the physics thread if allowed
    lockstep_fifo: false     # [-] fast lockstep: simulation thread SCHED_FIFO too (faster; starves others)
    cpu_affinity: ''         # [-] real time: CPUs of the physics thread, e.g. '1' ('' = any)
    callback_guard: 0.0002   # [s] real time: callbacks served up to this long before each step
    start_paused: false      # [-] start with the simulation paused
    # initial_x: 0.0         # [m] start position, east (unset: the world's start)
    # initial_y: 0.0         # [m] start position, north (unset: the world's start)
    # initial_yaw: 0.0       # [rad] start heading, ENU yaw (unset: the world's start)
    model_params_file: ''    # [-] model parameter YAML ('' = shipped calibrated defaults)

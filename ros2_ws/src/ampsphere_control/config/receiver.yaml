# RF receiver (paper Section 2.3) and the camera pan servo it drives directly.
# Channel calibration follows ArduPilot RCx_MIN / TRIM / MAX / REVERSED / DZ.
# Channel map: CH1 roll ESC, CH2 spin ESC, CH3 camera pan, CH5 mode switch.
/**:
  ros__parameters:
    # 23063 = 0x5A17, teleop's default transmitter_id
    bound_transmitter_id: 23063  # [-] the only transmitter id whose frames count (default 0x5A17)
    failsafe_timeout: 1.0  # [s] no accepted frame for this long enters failsafe (RC_FS_TIMEOUT)
    override_timeout: 0.5  # [s] an override counts while younger than this (RC_OVERRIDE_TIME)
    control_range: 500.0  # [m] frames are lost beyond this distance from the transmitter
    video_range: 60.0  # [m] camera video link is lost beyond this distance from the transmitter
    transmitter_x: 0.0  # [m] transmitter position, east (world frame)
    transmitter_y: 0.0  # [m] transmitter position, north (world frame)
    mode_manual_below_us: 1300  # [us] CH5 below this selects MANUAL
    mode_auto_above_us: 1700  # [us] CH5 above this selects AUTO
    frame_rate_window: 1.0  # [s] averaging window of frame_rate_hz
    # [-] after a failsafe accept any sequence (transmitter restarted its counter)
    resync_sequence_after_failsafe: true
    # CH1 roll ESC
    rc1_min: 1000  # [us] CH1 RC1_MIN: pulse at full negative stick
    rc1_trim: 1500  # [us] CH1 RC1_TRIM: pulse at stick centre
    rc1_max: 2000  # [us] CH1 RC1_MAX: pulse at full positive stick
    rc1_reversed: false  # [-] CH1 RC1_REVERSED: flip the direction
    rc1_dz: 0  # [us] CH1 RC1_DZ: dead zone half-width around trim
    rc1_failsafe_us: 1500  # [us] CH1 output in failsafe; 0 holds the last output
    # CH2 spin ESC
    rc2_min: 1000  # [us] CH2 RC2_MIN: pulse at full negative stick
    rc2_trim: 1500  # [us] CH2 RC2_TRIM: pulse at stick centre
    rc2_max: 2000  # [us] CH2 RC2_MAX: pulse at full positive stick
    rc2_reversed: false  # [-] CH2 RC2_REVERSED: flip the direction
    rc2_dz: 0  # [us] CH2 RC2_DZ: dead zone half-width around trim
    rc2_failsafe_us: 1500  # [us] CH2 output in failsafe; 0 holds the last output
    # CH3 camera pan servo
    rc3_min: 1000  # [us] CH3 RC3_MIN: pulse at full negative stick
    rc3_trim: 1500  # [us] CH3 RC3_TRIM: pulse at stick centre
    rc3_max: 2000  # [us] CH3 RC3_MAX: pulse at full positive stick
    rc3_reversed: false  # [-] CH3 RC3_REVERSED: flip the direction
    rc3_dz: 0  # [us] CH3 RC3_DZ: dead zone half-width around trim
    rc3_failsafe_us: 0  # [us] CH3 output in failsafe; 0 holds the last output
    # CH4 unused
    rc4_min: 1000  # [us] CH4 RC4_MIN: pulse at full negative stick
    rc4_trim: 1500  # [us] CH4 RC4_TRIM: pulse at stick centre
    rc4_max: 2000  # [us] CH4 RC4_MAX: pulse at full positive stick
    rc4_reversed: false  # [-] CH4 RC4_REVERSED: flip the direction
    rc4_dz: 0  # [us] CH4 RC4_DZ: dead zone half-width around trim
    rc4_failsafe_us: 0  # [us] CH4 output in failsafe; 0 holds the last output
    # CH5 mode switch (modes decode the raw pulse)
    rc5_min: 1000  # [us] CH5 RC5_MIN: pulse at full negative stick
    rc5_trim: 1500  # [us] CH5 RC5_TRIM: pulse at stick centre
    rc5_max: 2000  # [us] CH5 RC5_MAX: pulse at full positive stick
    rc5_reversed: false  # [-] CH5 RC5_REVERSED: flip the direction
    rc5_dz: 0  # [us] CH5 RC5_DZ: dead zone half-width around trim
    rc5_failsafe_us: 0  # [us] CH5 output in failsafe; 0 holds the last output
    # CH6 to CH9 unused
    rc6_min: 1000  # [us] CH6 RC6_MIN: pulse at full negative stick
    rc6_trim: 1500  # [us] CH6 RC6_TRIM: pulse at stick centre
    rc6_max: 2000  # [us] CH6 RC6_MAX: pulse at full positive stick
    rc6_reversed: false  # [-] CH6 RC6_REVERSED: flip the direction
    rc6_dz: 0  # [us] CH6 RC6_DZ: dead zone half-width around trim
    rc6_failsafe_us: 0  # [us] CH6 output in failsafe; 0 holds the last output
    rc7_min: 1000  # [us] CH7 RC7_MIN: pulse at full negative stick
    rc7_trim: 1500  # [us] CH7 RC7_TRIM: pulse at stick centre
    rc7_max: 2000  # [us] CH7 RC7_MAX: pulse at full positive stick
    rc7_reversed: false  # [-] CH7 RC7_REVERSED: flip the direction
    rc7_dz: 0  # [us] CH7 RC7_DZ: dead zone half-width around trim
    rc7_failsafe_us: 0  # [us] CH7 output in failsafe; 0 holds the last output
    rc8_min: 1000  # [us] CH8 RC8_MIN: pulse at full negative stick
    rc8_trim: 1500  # [us] CH8 RC8_TRIM: pulse at stick centre
    rc8_max: 2000  # [us] CH8 RC8_MAX: pulse at full positive stick
    rc8_reversed: false  # [-] CH8 RC8_REVERSED: flip the direction
    rc8_dz: 0  # [us] CH8 RC8_DZ: dead zone half-width around trim
    rc8_failsafe_us: 0  # [us] CH8 output in failsafe; 0 holds the last output
    rc9_min: 1000  # [us] CH9 RC9_MIN: pulse at full negative stick
    rc9_trim: 1500  # [us] CH9 RC9_TRIM: pulse at stick centre
    rc9_max: 2000  # [us] CH9 RC9_MAX: pulse at full positive stick
    rc9_reversed: false  # [-] CH9 RC9_REVERSED: flip the direction
    rc9_dz: 0  # [us] CH9 RC9_DZ: dead zone half-width around trim
    rc9_failsafe_us: 0  # [us] CH9 output in failsafe; 0 holds the last output
    # Camera pan servo on CH3
    pan_pulse_min_us: 1000  # [us] CH3 pulse at the pan angle pan_angle_min
    pan_pulse_max_us: 2000  # [us] CH3 pulse at the pan angle pan_angle_max
    pan_angle_min: -1.570796  # [rad] pan angle at pan_pulse_min_us
    pan_angle_max: 1.570796  # [rad] pan angle at pan_pulse_max_us
    pan_max_rate: 5.236  # [rad/s] servo slew rate (0.2 s per 60 deg); 0 moves instantly

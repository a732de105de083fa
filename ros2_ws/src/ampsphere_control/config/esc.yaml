# Bidirectional brushed-motor ESC (roll and spin ESCs share these defaults).
# slew_time is the time for |duty| 0 -> 1, so -1 -> +1 takes 2 * slew_time.
/**:
  ros__parameters:
    neutral_us: 1500  # [us] input pulse at zero duty
    deadband_us: 20  # [us] half-width of the zero-duty band around neutral
    min_us: 1000  # [us] input pulse at full reverse (duty -1)
    max_us: 2000  # [us] input pulse at full forward (duty +1)
    slew_time: 0.5  # [s] time for the duty to go from 0 to full scale; 0 disables the slew limit
    arm_time: 0.0  # [s] safe start: input must stay neutral this long to arm; 0 arms at once
    cutoff_voltage: 19.2  # [V] undervoltage cut-off (6S lithium at 3.2 V per cell); 0 disables it
    # [V] supply must recover to cutoff_voltage + this to clear the undervoltage fault
    cutoff_hysteresis: 0.5

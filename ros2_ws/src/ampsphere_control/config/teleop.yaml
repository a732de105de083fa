# Pilot transmitter (keyboard or scripted mission).
# transmitter_id 23063 = 0x5A17, the receiver's default bound_transmitter_id.
/**:
  ros__parameters:
    transmitter_id: 23063  # [-] id sent in every frame (default 0x5A17, the receiver default)
    frame_rate_hz: 70.0  # [Hz] frames per second
    initial_sequence: 0  # [-] sequence number of the first frame
    # [s] roll / spin sticks return to centre this long after the last key repeat
    key_release_timeout: 0.6
    roll_scale: 0.5  # [-] initial roll throw of the w / s keys, in (0, 1]
    spin_scale: 0.5  # [-] initial spin throw of the a / d keys, in (0, 1]
    # [Hz] keyboard mode: redraws per second of the pilot's status area, in [0, 30] (0: none)
    display_rate_hz: 4.0
    display_plain_period: 2.0  # [s] output not a terminal: one plain status line this often
    mission: ''  # [-] mission YAML path, or a name in the package's missions/; '' for keyboard

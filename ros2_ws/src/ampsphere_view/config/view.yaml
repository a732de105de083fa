# The view node (ampsphere view, ampsphere up --view): the graph in Foxglove. Every
# parameter is read at start (read-only); ranges inclusive (viewparams.VIEW_SPECS).
/**:
  ros__parameters:
    host: 127.0.0.1        # [-] address the Foxglove WebSocket server listens on (loopback)
    port: 8765             # [-] TCP port, 0-65535 (0: a free port, logged)
    scene_rate_hz: 20.0    # [Hz] transforms and server time, 0.1-100
    entity_rate_hz: 2.0    # [Hz] robot entities and trail (they persist), 0.01-100, <= scene
    world_rate_hz: 1.0     # [Hz] ground / water / transmitter, 0.01-100, <= scene
    relay_max_rate_hz: 100.0  # [Hz] relayed topics faster are decimated (the relay wakes at most this often), 0-1e6; 0 = never
    relay_throttled: true  # [-] read a watched T from its publisher's T_throttle while it has one (fast mode's state_throttle, <= 100 Hz of wall time); false: T itself
    trail_seconds: 30.0    # [s] length of the trail, 0.1-3600
    extent: 15.0           # [m] half-width of the ground and water patch, 0.5-500
    world: ''              # [-] world to draw ('' = the medium's)
    medium: water          # [-] 'water' or 'land' (the world when 'world' is empty)
    transmitter_x: 0.0     # [m] pilot's transmitter, east (as the receiver's), +-1e6
    transmitter_y: 0.0     # [m] pilot's transmitter, north, +-1e6
    video_range: 60.0      # [m] video range ring (Table 1), 1-1e5
    control_range: 500.0   # [m] control range ring (Table 1), 1-1e5
    relay: true            # [-] offer every ROS topic (subscribed while a client watches it)
    relay_exclude: ''      # [-] regular expression of topics not to offer
    relay_best_effort: '.*'  # [-] regular expression (re.search in the full name) of topics the relay reads best effort (transient-local ones: as offered); '' = all as offered
    nice: 5                # [-] niceness added to every thread of the view process, 0-19
    services: true         # [-] offer the graph's Trigger / SetBool services to Foxglove
    parameters: true       # [-] offer the graph nodes' parameters (get / set) to Foxglove
    robots: ''             # [-] several robots: their names, comma-separated ('' = the one robot of the namespace)

# The onboard camera node: what the camera on the IDU sees, JPEG at 10 Hz. Every parameter
# is read at start (read-only); ranges inclusive (viewparams.CAMERA_SPECS).
/**:
  ros__parameters:
    width: 320             # [px] image width, 8-1920
    height: 240            # [px] image height, 8-1080
    rate_hz: 10.0          # [Hz] frame rate (of wall time), 0.1-30
    hfov_deg: 70.0         # [deg] horizontal field of view, 1-170
    jpeg_quality: 80       # [-] JPEG quality, 1-95
    samples: 16            # [-] ray-march samples per ray, 8-256
    max_distance: 300.0    # [m] farthest ground drawn, 1-5000
    world: ''              # [-] world to render ('' = the medium's)
    medium: water          # [-] 'water' or 'land' (the world when 'world' is empty)
    nice: 10               # [-] niceness added to every thread of the process, 0-19

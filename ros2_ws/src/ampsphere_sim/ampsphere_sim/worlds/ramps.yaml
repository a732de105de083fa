# ramps: three dry ramps of 2, 5 and 8 deg, each 5 m long (rise 5 m tan(alpha)), with 5 m of
# flat ground before, between and after them (10 m after the last). The pendulum's static
# limit is asin(m_r l_OA / (M R)) = 10.0 deg; whether the drive climbs them is the model's.
# Format: docs/world.md (every key, its unit and range).
description: Dry ramps of 2, 5 and 8 deg (5 m each, starting at x = 0, 10 and 20 m), flat between.
ground:
  profile: [                 # [m] [x, z]; the flat beyond both ends continues forever
    [-10.0, 0.000000],
    [0.0, 0.000000],
    [5.0, 0.174604],
    [10.0, 0.174604],
    [15.0, 0.612047],
    [20.0, 0.612047],
    [25.0, 1.314751],
    [35.0, 1.314751]]
  friction: 0.8              # [-]
start: {x: -5.0, y: 0.0, yaw_deg: 0.0}   # [m, m, deg]: facing the ramps (+x)

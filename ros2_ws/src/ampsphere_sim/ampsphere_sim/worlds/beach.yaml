# beach: out of the water and up onto land. Deep water (0.8 m, more than twice the sphere's
# 0.35 m) for x < -6 m, a sandy slope of atan(1.0 / 14) = 4.09 deg rising east out of it (the
# waterline z = 0 at x = 5.2 m), then dry land 0.2 m above the water for x > 8 m.
# Format: docs/world.md (every key, its unit and range).
description: Deep water, a 4.1 deg sandy beach (waterline x = 5.2 m), dry land beyond x = 8 m.
ground:
  profile: [[-20.0, -0.8], [-6.0, -0.8], [8.0, 0.2], [30.0, 0.2]]   # [m] [x, z]
  friction: 0.7        # [-] dry sand
  friction_wet: 0.5    # [-] wet sand under water
water:
  level: 0.0           # [m]
  current: [0.0, 0.0]  # [m/s]
  waves: {height: 0.0, period: 2.0, direction_deg: 0.0}   # [m, s, deg]: calm
start: {x: -8.0, y: 0.0, yaw_deg: 0.0}   # [m, m, deg]: floating, facing the beach (+x)

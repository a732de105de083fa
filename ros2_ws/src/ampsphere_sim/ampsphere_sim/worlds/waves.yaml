# waves: a pond 3 m deep with regular waves. H = 0.1 m (under a third of the sphere's 0.35 m),
# T = 2 s: lambda = 6.2 m (k h = 3.0, almost deep water; 18 sphere diameters), steepness
# H / lambda = 0.016 (far from breaking at 1/7). omega = 3.14 rad/s lies well below the
# floating robot's heave natural frequency (about 7-10 rad/s), so it should ride the waves.
# Format: docs/world.md (every key, its unit and range).
description: A 3 m deep pond with regular waves (H = 0.1 m, T = 2 s, travelling toward +x).
ground:
  profile: [[0.0, -3.0]]   # [m] flat bottom 3 m down
  friction: 0.8            # [-]
  friction_wet: 0.5        # [-]
water:
  level: 0.0               # [m]
  current: [0.0, 0.0]      # [m/s]
  waves: {height: 0.1, period: 2.0, direction_deg: 0.0}   # [m, s, deg]
start: {x: 0.0, y: 0.0, yaw_deg: 0.0}   # [m, m, deg]

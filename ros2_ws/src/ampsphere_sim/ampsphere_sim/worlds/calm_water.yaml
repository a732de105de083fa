# calm_water: today's water runs. Deep still water; the ground lies far below the robot.
# Format: docs/world.md (every key, its unit and range).
description: Deep, still water (level z = 0 m, ground 100 m below; the paper's pool runs).
ground:
  profile: [[0.0, -100.0]]   # [m] flat bottom, out of the robot's reach
  friction: 0.8              # [-] dry shell-ground Coulomb coefficient
  friction_wet: 0.5          # [-] the same under water (never reached here)
water:
  level: 0.0                 # [m] z of the still surface
  current: [0.0, 0.0]        # [m/s] ENU
  waves: {height: 0.0, period: 2.0, direction_deg: 0.0}   # [m, s, deg]: none
start: {x: 0.0, y: 0.0, yaw_deg: 0.0}   # [m, m, deg]: floats

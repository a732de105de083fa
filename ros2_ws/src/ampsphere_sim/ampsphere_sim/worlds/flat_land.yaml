# flat_land: today's land runs. Dry, flat, level ground at z = 0 everywhere.
# Format: docs/world.md (every key, its unit and range).
description: Dry, flat ground at z = 0 m (the paper's land experiments).
ground:
  profile: [[0.0, 0.0]]   # [m] one [x, z] point: flat at z = 0 everywhere
  friction: 0.8           # [-] shell-ground Coulomb coefficient (the model's mu_ground)
start: {x: 0.0, y: 0.0, yaw_deg: 0.0}   # [m, m, deg]

# arena: two robots on flat, dry ground, 3 m apart and facing each other, so that flown
# forward they meet in the middle (sphere-sphere contact, docs/model.md).
# Format: docs/world.md (every key, its unit and range; `robots` lists the robots).
description: Two robots, red and blue, facing each other 3 m apart on flat dry ground.
ground:
  profile: [[0.0, 0.0]]   # [m] flat at z = 0 everywhere
  friction: 0.8           # [-] shell-ground Coulomb coefficient
robots:                   # name: namespace /NAME; x, y [m]; yaw_deg [deg]; transmitter_id [-]
  - {name: red, x: -1.5, y: 0.0, yaw_deg: 0.0, transmitter_id: 23063}     # 0x5A17
  - {name: blue, x: 1.5, y: 0.0, yaw_deg: 180.0, transmitter_id: 23064}   # 0x5A18

# A commented example world for ampsphere: every key, its unit and its range.
# Use it with:  ./ampsphere simulate --world examples/world.yaml
#               ./ampsphere up --world examples/world.yaml
# The format reference is docs/world.md. Axes are ENU (REP-103): x east, y north, z up;
# every length is in metres, every angle in degrees, every time in seconds.
# Every number must be finite and at most 1e6 in magnitude; unknown keys are errors.

description: A shallow bay with a 5 deg beach and a gentle swell.   # free text (optional)

ground:                         # required: the ground surface z_g(x, y) [m]
  # Exactly one of `profile` and `heightfield`.
  # profile: [x, z] points [m], x strictly increasing, at least one point. z_g is linear between
  # points, flat beyond both ends, and the same for every y (a beach along the x axis).
  profile: [[-30.0, -1.2], [-8.0, -1.2], [6.0, 0.02], [40.0, 0.02]]
  # heightfield: a grid instead (z[j][i] at x = x0 + i spacing, y = y0 + j spacing: one row per
  # y, successive rows step north). Bilinear between nodes; beyond the grid the edge value is
  # extended (the ground stays at the edge's height, flat across the edge).
  # heightfield:
  #   origin: [-2.0, -1.0]     # [m] (x0, y0): position of z[0][0]; default [0, 0]
  #   spacing: 1.0             # [m] grid step along x and y, > 0
  #   z: [[0.0, 0.1, 0.2],     # [m] rows of equal length (rectangular), at most 1e6 nodes
  #       [0.0, 0.1, 0.3]]
  friction: 0.7                 # [-] dry shell-ground Coulomb coefficient, in (0, 2]; default 0.8
  friction_wet: 0.5             # [-] the same under water, in (0, 2]; default: `friction`

water:                          # optional: omit it (or write `water: null`) for a dry world
  level: 0.0                    # [m] z of the still surface; above the lowest ground point
  current: [0.05, 0.0]          # [m/s] uniform current (east, north), each within +-10; default 0
  waves:                        # optional: regular linear (Airy) waves; default: none
    height: 0.06                # [m] crest to trough H = 2 a, >= 0, H / wavelength <= 1/7
    period: 3.0                 # [s] T, in [0.05, 1000]; the wavelength follows from the depth
    direction_deg: 0.0          # [deg] direction of travel, counter-clockwise from east (+x)
  # depth: 1.2                  # [m] h of the dispersion relation, > 0; default:
                                #     level - lowest ground, at most 100

start:                          # optional: where the robot starts (it rests or floats there)
  x: -12.0                      # [m] on the map: inside the profile's x range (a heightfield's
  y: 0.0                        # [m] rectangle); default 0
  yaw_deg: 0.0                  # [deg] heading, counter-clockwise from east (+x); default 0

# Several robots instead of `start` (the two are exclusive): one mapping per robot, each with
# its own namespace /NAME, receiver and transmitter. Without `robots` the world holds one robot
# named `ampsphere` at `start`, bound to transmitter 0x5A17 (the single-robot graph).
# robots:
#   - name: red                 # a ROS name: a letter, then letters, digits, single '_'
#     x: -12.0                  # [m] on the map, like start.x
#     y: 0.0                    # [m]
#     yaw_deg: 0.0              # [deg]
#     transmitter_id: 23063     # [-] integer in [0, 2^32), unique; default 0x5A17 + index
#   - {name: blue, x: -12.0, y: 1.0, yaw_deg: 0.0, transmitter_id: 23064}

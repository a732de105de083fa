# Beach landing: out of the water, up the beach onto dry land, and back into the water.
# In the `beach` world (docs/world.md) the robot starts floating at x = -8 m facing east; the
# 4.1 deg sandy slope rises from x = -6 m, crosses the waterline at x = 5.2 m and meets dry land
# 0.2 m above the water at x = 8 m. AUTO holds the heading (east) while the speed setpoint
# drives it: forward through the water and up the slope, a pause on land, then astern back down
# the beach into the water. Run it with:
#   ./ampsphere up --world beach     and     ./ampsphere teleop --mission beach_landing
name: beach_landing
description: Swim east to the beach, climb onto dry land (x > 8 m), pause, reverse into the water.
medium: shore          # informational for bring-up: water, shore and land in one run
world: beach           # bring-up: ampsphere up --world beach
steps:
  - at: 0.0            # [s] since mission start
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    setpoints: {speed: 0.0, heading: 0.0}   # [m/s], [rad] east, toward the beach
  - at: 2.0
    sticks: {mode: auto}
  - at: 3.0
    setpoints: {speed: 0.4}                # [m/s] swim and climb
    ramp: 3.0
  - at: 60.0
    setpoints: {speed: 0.0}                # on land (x about 13 m): stop
    ramp: 3.0
  - at: 70.0
    setpoints: {speed: -0.3}               # astern, down the beach into the water
    ramp: 3.0
  - at: 130.0
    setpoints: {speed: 0.0}                # afloat again (x about -3 m)
    ramp: 3.0
  - at: 137.0
    sticks: {mode: manual}
  - at: 140.0
    end: true

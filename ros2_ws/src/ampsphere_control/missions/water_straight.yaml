# Full forward roll on water: the paper's straight-line test on the water (Section 4.3 b).
# The robot approaches its water top speed (the paper: about 0.4 m/s; the model: 0.32 m/s,
# docs/model.md) within a few seconds of full throttle, then coasts to rest after the stick
# returns to centre.
name: water_straight
description: Full forward roll on water for 25 s, then neutral and coast.
medium: water          # informational for bring-up
steps:
  - at: 0.0            # [s] since mission start
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 2.0
    sticks: {roll: 1.0}            # full forward; the ESC slew limit shapes the start
  - at: 27.0
    sticks: {roll: 0.0}            # neutral: coast
  - at: 35.0
    end: true

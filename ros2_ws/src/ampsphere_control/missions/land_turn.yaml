# Curvilinear motion on land (paper Fig. 10): roll forward and spin the rotator at the same
# time so the robot follows a curve. The spin stays moderate to keep the curvature below the
# threshold at which the fins would touch the ground.
name: land_turn
description: Roll forward at 60 % on land, curve with 40 % spin for 10 s, straighten, stop.
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 0.6}
    ramp: 1.0                      # [s] roll 0 -> 0.6 over 1 s
  - at: 4.0
    sticks: {spin: 0.4}            # start the curve
  - at: 14.0
    sticks: {spin: 0.0}            # straighten
  - at: 16.0
    sticks: {roll: 0.0}
    ramp: 1.0
  - at: 20.0
    end: true

# Paper Fig. 10: curvilinear motion on land by rolling and spinning at once. A spin stick of
# 0.4 while rolling at full output leans the main axis (gyroscopic precession) and bends the
# path to a curvature above the threshold at which the fins touch the ground (about
# 2.1 1/m, a lean of about 21 deg; docs/model.md).
name: fig10_curve_tight
description: Roll at full output on land, spin 0.4 for 3 s (curvature above the fin-contact threshold).
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 1.0}
  - at: 4.0
    sticks: {spin: 0.4}
  - at: 7.0
    sticks: {spin: 0.0}
  - at: 10.0
    sticks: {roll: 0.0}
  - at: 12.0
    end: true

# Paper Fig. 12: on water, constant full rolling-motor output (with and without fins, the
# fins being a bring-up parameter). Full forward 1 s after the start, held 20 s, then neutral.
name: fig12_full_roll
description: Full forward roll for 20 s from rest, then neutral and coast 2 s.
medium: water
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 1.0}            # full forward: the ESC's slew limit shapes the start
  - at: 21.0
    sticks: {roll: 0.0}
  - at: 23.0
    end: true

# water_straight, shortened for tests/test_graph_behaviour.py's reproducibility check (run twice):
# full forward roll on water for 12 s (the robot is near its water top speed within a few
# seconds), then neutral and coast. The shipped mission (25 s forward) is what the demo and the
# recorded-graph tests fly.
name: water_straight_short
description: Full forward roll on water for 12 s, then neutral and coast.
medium: water          # informational for bring-up
steps:
  - at: 0.0            # [s] since mission start
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 2.0
    sticks: {roll: 1.0}            # full forward; the ESC slew limit shapes the start
  - at: 14.0
    sticks: {roll: 0.0}            # neutral: coast
  - at: 20.0
    end: true

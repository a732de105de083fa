# Speed loop step response on water: engage AUTO at rest, then step the speed setpoint
# 0 -> 0.3 m/s (no ramp) and hold it 20 s. Target: within +-0.03 m/s in 15 s, overshoot
# at most 20 % (docs/control.md).
name: pid_speed_step
description: AUTO on water, speed setpoint step 0 -> 0.3 m/s, held 20 s.
medium: water
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
    setpoints: {speed: 0.0}
  - at: 1.0
    sticks: {mode: auto}
  - at: 3.0
    setpoints: {speed: 0.3}        # [m/s] the step
  - at: 23.0
    setpoints: {speed: 0.0}
  - at: 24.0
    sticks: {mode: manual}
  - at: 25.0
    end: true

# Heading loop step response on land: engage AUTO at rest (heading held at 0 = east), then
# step the heading setpoint to north (+90 deg) and hold it. Target: within 5 deg
# (docs/control.md).
name: pid_heading_step
description: AUTO on land, heading setpoint step 0 -> 90 deg, held 10 s.
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
    setpoints: {speed: 0.0}
  - at: 1.0
    sticks: {mode: auto}
  - at: 3.0
    setpoints: {heading: 1.5707963}  # [rad] north
  - at: 13.0
    sticks: {mode: manual}
  - at: 14.0
    end: true

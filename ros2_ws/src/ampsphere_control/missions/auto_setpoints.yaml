# AUTO with speed and heading setpoints: the roll and spin PID loops take CH1 / CH2 through
# overrides. The mode switch is shown in MANUAL first, as the receiver requires before it
# engages AUTO. Headings are ENU yaw [rad] (0 = east, pi/2 = north).
name: auto_setpoints
description: Engage AUTO, hold 0.3 m/s, turn to north, then stop and return to MANUAL.
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    setpoints: {speed: 0.0}        # hold still while engaging; heading held at engagement
  - at: 2.0
    sticks: {mode: auto}
  - at: 3.0
    setpoints: {speed: 0.3}
    ramp: 2.0                      # [s] speed 0 -> 0.3 m/s over 2 s
  - at: 15.0
    setpoints: {heading: 1.57}     # [rad] turn to north
  - at: 30.0
    setpoints: {speed: 0.0}
  - at: 35.0
    sticks: {mode: manual}
  - at: 38.0
    end: true

# Paper Table 1, range: drive straight away from the pilot at full speed on land. Started a
# few metres short of the video range (60 m) or the control range (500 m) by bring-up
# parameters, the run shows the video link lost, then the frames lost, the receiver's
# failsafe and the robot coming to rest.
name: range_drive
description: Full forward on land for 24 s, away from the transmitter.
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 1.0}
  - at: 25.0
    sticks: {roll: 0.0}
  - at: 27.0
    end: true

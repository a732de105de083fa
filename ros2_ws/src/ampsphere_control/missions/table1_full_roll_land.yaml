# Paper Table 1, top speed on ground: full forward on land until the speed is steady.
name: table1_full_roll_land
description: Full forward roll on land for 12 s from rest, then neutral.
medium: land
steps:
  - at: 0.0
    sticks: {roll: 0.0, spin: 0.0, pan: 0.0, mode: manual}
  - at: 1.0
    sticks: {roll: 1.0}
  - at: 13.0
    sticks: {roll: 0.0}
  - at: 15.0
    end: true

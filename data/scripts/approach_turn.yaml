# An approach with a turn, as the mission flies it (alight slam): take off beside the pad's line,
# turn right toward it, fly forward and sideways, climbing a little; forward camera only.
start: {x: -2.0, y: 1.0, z: 0.0, yaw_deg: 0}
steps:
  - {at: 0.0, takeoff: true}
  - {at: 4.5, command: [0.0, 0.0, 0.3, 0.0]}
  - {at: 5.4, hover: true}
  - {at: 6.0, command: [0.05, -0.1, 0.0, 0.15]}
  - {at: 10.5, hover: true}
end: 12.0

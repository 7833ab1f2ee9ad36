# A longer forward approach for the SLAM (alight slam): take off 3.3 m from the pad in a corner of
# the room, facing it, and fly toward it with a slow climb until over the pad's box (the sonar
# steps by its 0.14 m), on the forward camera only.
start: {x: -2.6, y: -2.0, z: 0.0, yaw_deg: 37.6}
steps:
  - {at: 0.0, takeoff: true}
  - {at: 5.0, command: [0.0, -0.12, 0.0, 0.1]}
  - {at: 13.5, hover: true}
end: 15.5

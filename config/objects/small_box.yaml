# A small liftable cube (001 Table 2: liftable lift, small -> cylindrical precision). Object
# frame O = the box centre, axes parallel to the world. It rests at table height in front of
# the robot (base at world (0, 0, 0.5)): the scenario provides the table top at z = 0.775.
# No parent and no joint: a free body in the emulator ("small": longest extent <= 0.06 m).
name: small_box
description: 5 cm wooden cube to pick and place
pose: {xyz: [0.55, -0.10, 0.0], rpy: [0, 0, 0]}
parts:
  - name: box
    size: [0.05, 0.05, 0.05]
    pose: {xyz: [0, 0, 0.80], rpy: [0, 0, 0]}
    dynamics: {mass: 0.08}

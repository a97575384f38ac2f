# A large liftable box (001 Table 2: liftable lift, large -> cylindrical power). Object
# frame O = the box centre, axes parallel to the world. It rests at table height in front of
# the robot (base at world (0, 0, 0.5)): the scenario provides the table top at z = 0.775.
# No parent and no joint: a free body; longest extent 0.20 m <= 0.30 m, so liftable, and
# > 0.06 m, so large. The hand closes across its 8 cm depth.
name: large_box
description: 20 x 8 x 12 cm box to pick and place
pose: {xyz: [0.55, 0.15, 0.0], rpy: [0, 0, 0]}
parts:
  - name: box
    size: [0.20, 0.08, 0.12]
    pose: {xyz: [0, 0, 0.835], rpy: [0, 0, 0]}
    dynamics: {mass: 0.6}

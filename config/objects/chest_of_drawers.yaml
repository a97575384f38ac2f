# A chest of drawers (001 §6.2.1: pulling drawers open). Object frame O = the carcass box
# centre; O's -y face is the front, turned toward the robot (base at world (0, 0, 0.5)) by
# the yaw of -90 degrees: O (x, y, z) is world (0.85 + y, -x, 0.65 + z).
#
# Each drawer is modelled by its overlay front panel (the box the robot sees) standing on the
# carcass front, on a prismatic joint along -y of its frame (out, toward the robot), closed at
# 0 = the lower limit, so the planner knows that pulling is the + sense. The mass in
# `dynamics` is the whole drawer's. The top and middle drawers have bar pulls on 35 mm
# standoffs (a gap: hook power behind the bar, approached from above); the bottom drawer has
# a low-profile pull 10 mm off the front (no gap: cylindrical precision, 001 Table 2).
name: chest_of_drawers
description: three-drawer chest; bar pulls on the top two drawers, a low pull on the bottom one
pose: {xyz: [0.85, 0.0, 0.0], rpy: [0, 0, -1.5708]}
parts:
  - name: carcass
    size: [0.60, 0.45, 0.90]               # spans 0.20-1.10 m above the floor
    pose: {xyz: [0, 0, 0.65], rpy: [0, 0, 0]}
    dynamics: {mass: 30.0}
  - name: drawer_top
    parent: carcass
    size: [0.56, 0.02, 0.26]
    pose: {xyz: [0, -0.235, 0.29], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [0, -1, 0], range: [0, 0.35]}
    dynamics: {damping: 4.0, friction: 1.5, mass: 2.5, stop_stiffness: 5000.0}
  - name: handle_top
    parent: drawer_top
    size: [0.14, 0.015, 0.015]             # bar pull; 35 mm clearance to the drawer front
    pose: {xyz: [0, -0.0525, 0.0], rpy: [0, 0, 0]}
  - name: drawer_middle
    parent: carcass
    size: [0.56, 0.02, 0.26]
    pose: {xyz: [0, -0.235, 0.0], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [0, -1, 0], range: [0, 0.35]}
    dynamics: {damping: 4.0, friction: 1.5, mass: 2.5, stop_stiffness: 5000.0}
  - name: handle_middle
    parent: drawer_middle
    size: [0.14, 0.015, 0.015]
    pose: {xyz: [0, -0.0525, 0.0], rpy: [0, 0, 0]}
  - name: drawer_bottom
    parent: carcass
    size: [0.56, 0.02, 0.26]
    pose: {xyz: [0, -0.235, -0.29], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [0, -1, 0], range: [0, 0.35]}
    dynamics: {damping: 4.0, friction: 1.5, mass: 3.0, stop_stiffness: 5000.0}
  - name: handle_bottom
    parent: drawer_bottom
    size: [0.14, 0.012, 0.015]             # low-profile pull; 10 mm clearance: no gap
    pose: {xyz: [0, -0.026, 0.0], rpy: [0, 0, 0]}

# A door with a lever handle (000 Fig. 3; DESIGN.md example). The handle's box stands
# 0.05 m off the door face (0.04 m clearance), pivots about its Y axis near the door edge
# and returns on a spring; turning it down (-) to its stop takes ~10 N at the grip.
name: office_door
description: office door with a lever handle; hinge on the left edge
pose: {xyz: [0.75, 0.30, 0.0], rpy: [0, 0, -1.5708]}   # root in world: handle side faces -x (the robot)
parts:
  - name: door
    size: [0.90, 0.04, 2.00]
    pose: {xyz: [0, 0, 1.0], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [0, 0, 1], origin: [-0.45, 0, 0], range: [0, 1.6]}
    dynamics: {damping: 2.0, friction: 0.5}
  - name: handle
    parent: door
    size: [0.12, 0.02, 0.02]
    pose: {xyz: [0.32, -0.07, 0.05], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [0, 1, 0], origin: [0.05, 0, 0], range: [-0.8, 0]}
    dynamics: {spring: 1.5, damping: 0.05}

# A bookshelf with three books on its upper shelf (001 §6.3, 002 §V: the book grasp). Object
# frame O = the bottom board's box centre; O's -y side is the open front, turned toward the
# robot (base at world (0, 0, 0.5)) by the yaw of -90 degrees: O (x, y, z) is world
# (0.85 + y, -x, 0.01 + z).
#
# Boards are rigid children of the bottom board. Each book stands on shelf_upper with its
# back (the spine) toward the robot, 1 cm behind the shelf edge; its frame has x across the
# row (thickness), y from the spine into the shelf (depth), z up. A book tips out about the
# bottom edge of its back: a revolute joint along x through (0, -depth/2, -height/2), + moving
# the top toward the robot, 0 = standing (lower limit). The planner gives books no action of
# their own (001 §6.3 specifies the book grasp by hand); they classify as doors (a panel on a
# revolute joint), declared here for clarity.
name: bookshelf
description: open bookshelf, three books on the upper shelf that tip out about their spine edge
pose: {xyz: [0.85, 0.0, 0.0], rpy: [0, 0, -1.5708]}
parts:
  - name: bottom
    size: [0.76, 0.30, 0.02]
    pose: {xyz: [0, 0, 0.01], rpy: [0, 0, 0]}
    dynamics: {mass: 4.0}
  - name: side_left
    parent: bottom
    size: [0.02, 0.30, 1.30]
    pose: {xyz: [-0.39, 0, 0.64], rpy: [0, 0, 0]}
  - name: side_right
    parent: bottom
    size: [0.02, 0.30, 1.30]
    pose: {xyz: [0.39, 0, 0.64], rpy: [0, 0, 0]}
  - name: top
    parent: bottom
    size: [0.80, 0.30, 0.02]
    pose: {xyz: [0, 0, 1.30], rpy: [0, 0, 0]}
  - name: back
    parent: bottom
    size: [0.76, 0.01, 1.28]
    pose: {xyz: [0, 0.155, 0.65], rpy: [0, 0, 0]}
  - name: shelf_lower
    parent: bottom
    size: [0.76, 0.28, 0.02]
    pose: {xyz: [0, -0.01, 0.44], rpy: [0, 0, 0]}
  - name: shelf_upper                      # top face at world z = 0.86
    parent: bottom
    size: [0.76, 0.28, 0.02]
    pose: {xyz: [0, -0.01, 0.84], rpy: [0, 0, 0]}
  - name: book_red
    parent: shelf_upper
    class: door
    size: [0.035, 0.20, 0.24]
    pose: {xyz: [-0.10, -0.03, 0.13], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [1, 0, 0], origin: [0, -0.10, -0.12], range: [0, 0.5]}
    dynamics: {damping: 0.02, friction: 0.05, mass: 0.45}
  - name: book_green
    parent: shelf_upper
    class: door
    size: [0.030, 0.21, 0.25]
    pose: {xyz: [-0.0655, -0.025, 0.135], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [1, 0, 0], origin: [0, -0.105, -0.125], range: [0, 0.5]}
    dynamics: {damping: 0.02, friction: 0.05, mass: 0.40}
  - name: book_blue
    parent: shelf_upper
    class: door
    size: [0.040, 0.19, 0.23]
    pose: {xyz: [-0.0285, -0.035, 0.125], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [1, 0, 0], origin: [0, -0.095, -0.115], range: [0, 0.5]}
    dynamics: {damping: 0.02, friction: 0.05, mass: 0.50}

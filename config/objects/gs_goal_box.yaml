# Grasp-selection bench (004 §IV-A): the walled goal box, a low cubby open toward the robot
# (-x): floor, roof, back and side walls. The T goes in cross bar first, sliding along +x;
# 4.8 cm of headroom leaves no room for the hand, so only a grasp on the part of the stem
# that stays outside (the last ~9 cm) can place it (004's "box into the shelf" case).
name: gs_goal_box
description: low walled cubby open toward the robot, the pick-and-place goal
pose: {xyz: [0.60, 0.36, 0.50], rpy: [0, 0, 0]}      # floor centre, on the table top
parts:
  - name: floor
    size: [0.16, 0.21, 0.01]
    pose: {xyz: [0, 0, 0.005], rpy: [0, 0, 0]}
  - name: roof
    parent: floor
    size: [0.16, 0.21, 0.01]
    pose: {xyz: [0, 0, 0.058], rpy: [0, 0, 0]}
  - name: wall_back
    parent: floor
    size: [0.01, 0.21, 0.048]
    pose: {xyz: [0.085, 0, 0.029], rpy: [0, 0, 0]}
  - name: wall_left
    parent: floor
    size: [0.16, 0.01, 0.048]
    pose: {xyz: [0, 0.10, 0.029], rpy: [0, 0, 0]}
  - name: wall_right
    parent: floor
    size: [0.16, 0.01, 0.048]
    pose: {xyz: [0, -0.10, 0.029], rpy: [0, 0, 0]}

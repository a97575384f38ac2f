# Grasp-selection bench, tool use: a screw at the bottom of a recessed hole (5 x 5 cm,
# 9 cm deep) in a block on the table. Only a hand on the handle leaves the shaft free to
# reach the screw.
name: gs_work_socket
description: block with a recessed screw hole (tool-use goal)
pose: {xyz: [0.55, 0.30, 0.50], rpy: [0, 0, 0]}
parts:
  - name: base
    size: [0.16, 0.16, 0.05]
    pose: {xyz: [0, 0, 0.025], rpy: [0, 0, 0]}
  - name: wall_back
    parent: base
    size: [0.01, 0.07, 0.09]
    pose: {xyz: [-0.03, 0, 0.07], rpy: [0, 0, 0]}
  - name: wall_front
    parent: base
    size: [0.01, 0.07, 0.09]
    pose: {xyz: [0.03, 0, 0.07], rpy: [0, 0, 0]}
  - name: wall_left
    parent: base
    size: [0.05, 0.01, 0.09]
    pose: {xyz: [0, 0.03, 0.07], rpy: [0, 0, 0]}
  - name: wall_right
    parent: base
    size: [0.05, 0.01, 0.09]
    pose: {xyz: [0, -0.03, 0.07], rpy: [0, 0, 0]}

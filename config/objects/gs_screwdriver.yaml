# Grasp-selection bench, tool scene (004 §IV-B, Table II): a box-tree screwdriver lying on
# the table. O is the handle's centre; the shaft runs along +x. Both parts fit the Barrett
# aperture, so a synthesiser proposes grasps on either.
name: gs_screwdriver
description: screwdriver, handle and shaft (tool-use / handover bench)
pose: {xyz: [0.50, -0.30, 0.514], rpy: [0, 0, 0]}   # lying on the table top z = 0.50
parts:
  - name: handle
    size: [0.10, 0.028, 0.028]
    dynamics: {mass: 0.08}
  - name: shaft
    parent: handle
    size: [0.12, 0.010, 0.010]
    pose: {xyz: [0.11, 0, 0], rpy: [0, 0, 0]}
    dynamics: {mass: 0.04}

# Grasp-selection bench: the work table in front of the robot (top at z = 0.50 m, the
# height of the arm base on its pedestal).
name: gs_table
description: work table, top at z = 0.50 m
pose: {xyz: [0.62, 0.0, 0.48], rpy: [0, 0, 0]}
parts:
  - name: top
    size: [0.80, 1.40, 0.04]

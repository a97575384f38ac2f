# Grasp-selection bench (004 §IV-A): second of the two obstacles between pick and place.
name: gs_pillar_b
description: obstacle between the pick area and the goal box
pose: {xyz: [0.66, 0.10, 0.65], rpy: [0, 0, 0]}
parts:
  - name: pillar
    size: [0.08, 0.08, 0.30]

# Grasp-selection bench, handover (004 §IV-B, Fig. 7's shared area): the person across the
# table as an obstacle. `hand_zone` is where the person's hand closes on the screwdriver's
# handle at the handover pose (the handle plus 3 cm all round); the robot's hand and arm
# must stay out of it, so the handle stays free.
name: gs_person
description: person receiving the tool; hand zone around the handover handle
pose: {xyz: [0.55, 0.40, 0.85], rpy: [0, 0, 0]}      # the handle's centre at the handover
parts:
  - name: hand_zone
    size: [0.088, 0.16, 0.088]
  - name: forearm
    parent: hand_zone
    size: [0.08, 0.25, 0.08]
    pose: {xyz: [0, 0.205, -0.02], rpy: [0, 0, 0]}
  - name: torso
    parent: hand_zone
    size: [0.45, 0.25, 0.70]
    pose: {xyz: [0, 0.45, 0.05], rpy: [0, 0, 0]}

# Grasp-selection bench (004 §IV-A): an asymmetric T-shaped object lying on the table, a
# stem with a cross bar at its +x end (2.8 cm square bars: they fit the Barrett aperture).
# Its centre of mass is near the cross bar, so a stability-only synthesiser prefers grasps
# there, which the goal (gs_goal_box: the cross bar goes in deep) does not leave room for.
name: gs_tee_object
description: T-shaped bar object (grasp-selection bench)
pose: {xyz: [0.55, -0.30, 0.514], rpy: [0, 0, 0]}   # stem centre; on the table top z = 0.50
parts:
  - name: stem
    size: [0.22, 0.028, 0.028]
    dynamics: {mass: 0.15}
  - name: bar
    parent: stem
    size: [0.028, 0.16, 0.028]
    pose: {xyz: [0.124, 0, 0], rpy: [0, 0, 0]}
    dynamics: {mass: 0.11}

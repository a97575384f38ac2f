# Lift scenarios (config/scenarios/lift_small.yaml, lift_large.yaml): a side table in front
# of the robot whose top is at z = 0.775 m, the height small_box and large_box stand at in
# their model files (so the scenarios place them without overrides). Base of the arm on
# the 0.5 m pedestal: the top is 0.275 m above the base, the boxes well inside the reach.
# One fixed box (no joint, longest extent > liftable_max): furniture, never moved.
name: lift_table
description: side table, top at z = 0.775 m
pose: {xyz: [0.60, 0.0, 0.755], rpy: [0, 0, 0]}
parts:
  - name: top
    size: [0.50, 0.80, 0.04]

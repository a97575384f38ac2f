# Lift the 5 cm cube 0.10 m off the side table and hold it (DESIGN.md, Scenarios and
# success: lift_small). The planner's lift (001 Table 2: liftable, small ->
# cylindrical_precision) adopts the Barrett lift posture lift_precision
# (config/hands/barrett.yaml action_adaptor), which opens the proximals outward (-0.6 rad)
# over the cube and closes the pads flat onto its faces.
# Success (ground truth, the emulator's body pose of the cube): raised >= 0.10 m above its
# start, held for 2 s after the task ends with the cube moving < 5 mm relative to the hand.
# Default robot base (the 0.5 m pedestal).
name: lift_small
description: lift the small box 0.10 m off the table and hold it 2 s
objects:
  - model: lift_table
  - model: small_box
request: {object: small_box, part: box, action: lift, travel: 0.12}   # the box creeps a few mm in the soft grip: lift 0.12 m to raise it 0.10
perception_error: {rotation_deg: 0, translation_m: 0}
success:
  lift: {object: small_box, height_m: 0.10, hold_s: 2.0, slip_m: 0.005}
timeout_s: 60

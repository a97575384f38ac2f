# Lift the 20 x 8 x 12 cm, 0.6 kg box 0.10 m off the side table and hold it (DESIGN.md,
# Scenarios and success: lift_large). The planner's lift (001 Table 2: liftable, large ->
# cylindrical_power) adopts the Barrett lift posture lift_power
# (config/hands/barrett.yaml action_adaptor): proximals opened outward (-0.6 rad) past the
# box's 8 cm depth, pads closed flat onto the upper part of its long faces.
# Success (ground truth, the emulator's body pose of the box): raised >= 0.10 m above its
# start, held for 2 s after the task ends with the box moving < 5 mm relative to the hand.
# Default robot base (the 0.5 m pedestal).
name: lift_large
description: lift the large box 0.10 m off the table and hold it 2 s
objects:
  - model: lift_table
  - model: large_box
request: {object: large_box, part: box, action: lift, travel: 0.12}   # the box creeps a few mm in the soft grip: lift 0.12 m to raise it 0.10
perception_error: {rotation_deg: 0, translation_m: 0}
success:
  lift: {object: large_box, height_m: 0.10, hold_s: 2.0, slip_m: 0.005}
timeout_s: 60

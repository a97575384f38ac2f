# Pick a standing block off the table and place it elsewhere on the table, past a pillar
# (004 §IV-A, DESIGN.md Scenarios: pick_place). The interaction planner selects the grasp
# among the box-model synthesiser's candidates (end-state comfort + confidence) and plans
# the arm path; the grasp controller reaches and closes on the selected grasp, the task
# controller follows the path (transport), lowers, releases and retreats.
# Success: the object's frame O (ground truth) within 2 cm / 10 deg of the goal, the task
# done, no unexpected contact during the transport.
#
# Robot base on the 0.5 m pedestal (the grasp-selection bench's set-up: the table top is
# at the base height, so grasps from above are in comfortable reach).
name: pick_place
description: pick the block off the table and place it past the pillar
objects:
  - model: gs_table
  - model: pp_block
    pose: {xyz: [0.55, -0.25, 0.57], rpy: [0, 0, 0]}
  - model: gs_pillar_a
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request:
  object: pp_block
  part: block
  action: pick_place
  goal: {xyz: [0.50, 0.25, 0.57], R: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]}   # yaw +90 deg
perception_error: {rotation_deg: 0, translation_m: 0}
success:
  pose_goal: {object: pp_block, xyz: [0.50, 0.25, 0.57], rpy: [0, 0, 1.5707963],
              position_tol_m: 0.02, rotation_tol_deg: 10.0}
timeout_s: 60

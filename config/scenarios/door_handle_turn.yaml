# Turn the office door's lever handle down to its stop (000 §V, Fig. 6; 001 §6.1).
# Success (DESIGN.md, Scenarios and success): the handle turned to its stop (>= 0.7 rad of
# its 0.8 rad range), the plan's force cap (15 N along the task direction) reached and
# never exceeded by more than 20 %.
name: door_handle_turn
description: turn the lever handle of the office door down to its stop
objects:
  - {model: office_door, pose: {xyz: [0.75, 0.30, 0.0], rpy: [0, 0, -1.5708]}}  # handle side faces the robot
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}     # the emulator's default pedestal
request: {object: office_door, part: handle, action: turn, sense: "-"}
perception_error: {rotation_deg: 0, translation_m: 0}
success:
  joint: office_door/handle
  at_least: 0.7
  force_cap: {reach_fraction: 0.9, max_overshoot: 0.2}
timeout_s: 40

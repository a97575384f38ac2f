# Turn the knob of the control panel (001 Table 1 "knob turn", Table 2: lateral preshape;
# the task is a rotation about the knob's axis, capped by the torque cap).
# Success (DESIGN.md): the knob turned by at least 90 deg.
name: knob_turn
description: turn the control panel's knob by a quarter turn or more
objects:
  - {model: control_panel, pose: {xyz: [0.70, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: control_panel, part: knob, action: turn, sense: "+"}
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: control_panel/knob, at_least: 1.5708}
timeout_s: 80

# Move the slider of the control panel along its track (001 Table 2: known direction ->
# one-finger precision preshape).
# Success (DESIGN.md): the slider moved by at least 0.05 m.
name: slider_move
description: push the control panel's slider along its track
objects:
  - {model: control_panel, pose: {xyz: [0.70, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: control_panel, part: slider, action: move, sense: "+"}
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: control_panel/slider, at_least: 0.05}
timeout_s: 50

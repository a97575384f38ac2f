# Press the mushroom button of the control panel (001 Table 2: a protruding compact button
# with a gap gets the lateral preshape; the task is a force reference of 5 N along Z_T).
# Success (DESIGN.md): the button pressed through its travel (7 of its 8 mm) with the
# force reference held.
name: button_push
description: press the mushroom button of the control panel
objects:
  - {model: control_panel, pose: {xyz: [0.70, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: control_panel, part: mushroom_button, action: push}
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: control_panel/mushroom_button, at_least: 0.007}
timeout_s: 40

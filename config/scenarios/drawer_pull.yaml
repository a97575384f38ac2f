# Pull the top drawer of the chest open by its bar pull (001 §6.2: drawers by force
# feedback; the trajectory tangent corrects the pull direction).
# Success (DESIGN.md, Scenarios and success): the drawer out by at least 0.15 m.
name: drawer_pull
description: pull the top drawer of the chest of drawers open
objects:
  - {model: chest_of_drawers, pose: {xyz: [0.85, 0.0, 0.0], rpy: [0, 0, -1.5708]}}  # fronts face the robot
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: chest_of_drawers, part: handle_top, action: push, sense: "+"}   # + = out of the carcass
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: chest_of_drawers/drawer_top, at_least: 0.15}
timeout_s: 60

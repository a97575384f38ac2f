# Pull the top drawer of the chest open by its bar pull (001 §6.2: drawers by force
# feedback; the trajectory tangent corrects the pull direction).
# Success (DESIGN.md, Scenarios and success): the drawer out by at least 0.15 m.
name: drawer_pull
description: pull the top drawer of the chest of drawers open
objects:
  - {model: chest_of_drawers, pose: {xyz: [0.85, 0.0, 0.0], rpy: [0, 0, -1.5708]}}  # fronts face the robot
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
# + = out of the carcass. travel 0.25 of the 0.35 m range: the 0.15 m goal and a margin.
# The full range ends with the arm at its reach (panda_joint2 near its limit): under
# +-5 deg / 2 cm of believed-pose error the whole-task check rejected 3 of 20 plans
# (bench seed 0), where the drawer sat a little further than believed.
request: {object: chest_of_drawers, part: handle_top, action: push, sense: "+", travel: 0.25}
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: chest_of_drawers/drawer_top, at_least: 0.15}
timeout_s: 60

# Open the office door by its handle without a hinge model (001 §6.2.1: the hand follows the
# door's arc from force feedback and the trajectory tangent; the task direction is only the
# handle's face normal at the start). This door opens away from the robot, so the "pull"
# of DESIGN.md's table is a push here: the handle's push action, sense + of the hinge.
# Success (DESIGN.md): the door opened by at least 20 deg.
name: door_open
description: push the office door open by its handle, following the hinge from force feedback
objects:
  - {model: office_door, pose: {xyz: [0.65, 0.30, 0.0], rpy: [0, 0, -1.5708]}}   # see above
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: office_door, part: handle, action: push, sense: "+", travel: 0.4}   # 23 deg: the 20 deg goal and a margin
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: office_door/door, at_least: 0.349}
timeout_s: 90

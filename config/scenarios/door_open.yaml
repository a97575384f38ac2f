# Open the office door (DESIGN.md's object task: turn the handle, then open the door by it)
# without a hinge model (001 §6.2.1: the hand follows the door's arc from force feedback and
# the trajectory tangent; the task direction is only the handle's face normal at the start).
# Step 1 turns the handle down to its stop (as door_handle_turn), releases it and backs the
# hand off; step 2 is `open` on the door: the planner grasps its handle and moves the door
# away from its closed stop at 0 (this door opens away from the robot, so the "pull" of the
# table is a push here). The office door model has no latch: turning the handle does not
# gate the door in the emulator, so step 2 alone would open it too.
# Success (DESIGN.md): the door opened by at least 20 deg.
name: door_open
description: turn the office door's handle, then open the door by it, following the hinge from force feedback
objects:
  - {model: office_door, pose: {xyz: [0.65, 0.30, 0.0], rpy: [0, 0, -1.5708]}}   # see above
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
object_task: {name: open_door, travel: 0.4}   # the door's travel: 23 deg, the 20 deg goal and a margin
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: office_door/door, at_least: 0.349}
timeout_s: 120

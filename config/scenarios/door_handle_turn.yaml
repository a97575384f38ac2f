# Turn the office door's lever handle down to its stop (000 §V, Fig. 6; 001 §6.1).
# Success (DESIGN.md, Scenarios and success): the handle turned to its stop (>= 0.7 rad of
# its 0.8 rad range), the plan's force cap (15 N along the task direction) reached and
# never exceeded by more than 20 %.
#
# Departures from the defaults, measured by the control engineer with the in-process
# lockstep loop (test/test_lockstep_door.py):
# - robot base at z = 0.7 m, not the 0.5 m pedestal: with the palm down, the pre-grasp
#   0.1 m above the handle is out of the Panda's reach from 0.5 m (panda_joint4 at its
#   limit);
# - the door is latched in this scenario (hinge friction 30 N m): a closed door does not
#   swing while its handle is turned;
# - handle return spring 0.6 N m/rad: the palm pushes the handle with its edge nearest the
#   pivot (a translating palm on a turning lever), 2.7-4.9 cm from it with the palm's
#   outer edge at the handle's end (planner: _patch_to_lever_end), where the model's
#   1.5 N m/rad needs ~27 N at the stop (the 15 N cap would end the turn near 0.45 rad);
#   0.6 gives the ~10 N at the grip that the object file describes (10.8 N at 0.79 rad,
#   measured in lockstep).
name: door_handle_turn
description: turn the lever handle of the office door down to its stop
objects:
  - model: office_door
    pose: {xyz: [0.75, 0.30, 0.0], rpy: [0, 0, -1.5708]}    # handle side faces the robot
    dynamics: {door: {friction: 30.0}, handle: {spring: 0.6}}
robot: {base: {xyz: [0, 0, 0.7], rpy: [0, 0, 0]}}
request: {object: office_door, part: handle, action: turn, sense: "-"}
perception_error: {rotation_deg: 0, translation_m: 0}
success:
  joint: office_door/handle
  at_least: 0.7
  force_cap: {reach_fraction: 0.9, max_overshoot: 0.2}
timeout_s: 40

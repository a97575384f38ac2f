# The sliding door of sliding_door.yaml with the sense of the motion unknown (001 Table 2's
# "unknown" rows: only the axis of the task is kept; both senses must be possible for the
# grasp, so the planner prefers a prehensile grasp of the handle strip over a push).
# Success (DESIGN.md): the door slid by at least 0.25 m.
name: sliding_door_unknown_sense
description: slide the left door of the sliding cabinet open, the sense of the motion unknown
objects:
  - {model: sliding_cabinet, pose: {xyz: [0.80, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: sliding_cabinet, part: handle_left, action: push, sense_unknown: true,
          travel: 0.28}   # 0.28 of the 0.36 m range: with the two-finger pinch the arm
#                           reached panda_joint5's limit at 0.27-0.29 m through ROS (measured)
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: sliding_cabinet/door_left, at_least: 0.25}
timeout_s: 60

# Slide the left door of the wall cabinet open by its handle strip (001 §6.2.2: the sliding
# door with force (F), vision-force (VF) and vision-force-tactile (VFT) control and 5 deg
# pose errors; the bench adds the errors).
# Success (DESIGN.md): the door slid by at least 0.25 m (the papers' criterion).
name: sliding_door
description: slide the left door of the sliding cabinet open
objects:
  - {model: sliding_cabinet, pose: {xyz: [0.80, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
request: {object: sliding_cabinet, part: handle_left, action: push, sense: "+", travel: 0.30}   # + = to the right; 0.30 of the 0.36 m range: the 0.25 m goal and a margin (the last 6 cm take the flange out of reach)
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: sliding_cabinet/door_left, at_least: 0.25}
timeout_s: 60

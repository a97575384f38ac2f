# A wall cabinet with two sliding doors (001 Fig. 11, §6.2.3). Object frame O = the body's
# box centre; like every furniture file here, O's -y face is the front, turned toward the
# robot (base at world (0, 0, 0.5)) by the yaw of -90 degrees: O (x, y, z) is world
# (0.80 + y, -x, 0.90 + z), so O's +x is the robot's right.
#
# The doors run on two tracks in front of the body: door_left in the back track, door_right
# in the front one, overlapping 4 cm in the middle. Each slides along X of its own frame and
# opens from 0 (closed, a limit, so the planner knows the sense): door_left to the right
# (behind door_right), door_right to the left. Each door carries a low vertical handle strip
# standing directly on its face (no gap for the fingers), so the planner picks hook precision
# for a known, parallel push, as in 001 §6.2.3. The tracks are 14 mm apart so door_left's
# handle clears door_right when it slides behind it.
name: sliding_cabinet
description: wall cabinet with two sliding doors on prismatic joints, each with a handle strip
pose: {xyz: [0.80, 0.0, 0.0], rpy: [0, 0, -1.5708]}
parts:
  - name: body
    size: [0.80, 0.35, 0.60]               # width x, depth y, height z; spans 0.60-1.20 m
    pose: {xyz: [0, 0, 0.90], rpy: [0, 0, 0]}
    dynamics: {mass: 15.0}                 # fixed to the wall: no joint
  - name: door_left
    parent: body
    size: [0.42, 0.018, 0.56]
    pose: {xyz: [-0.19, -0.186, 0.0], rpy: [0, 0, 0]}     # 2 mm in front of the body
    joint: {type: prismatic, axis: [1, 0, 0], range: [0, 0.36]}   # opens to the right
    dynamics: {damping: 6.0, friction: 1.0, mass: 2.5, stop_stiffness: 5000.0}
  - name: handle_left
    parent: door_left
    size: [0.02, 0.012, 0.12]              # vertical strip near the door's left (free) edge
    pose: {xyz: [-0.17, -0.015, 0.0], rpy: [0, 0, 0]}     # on the door face: no gap
  - name: door_right
    parent: body
    size: [0.42, 0.018, 0.56]
    pose: {xyz: [0.19, -0.219, 0.0], rpy: [0, 0, 0]}      # front track
    joint: {type: prismatic, axis: [-1, 0, 0], range: [0, 0.36]}  # opens to the left
    dynamics: {damping: 6.0, friction: 1.0, mass: 2.5, stop_stiffness: 5000.0}
  - name: handle_right
    parent: door_right
    size: [0.02, 0.012, 0.12]
    pose: {xyz: [0.17, -0.015, 0.0], rpy: [0, 0, 0]}

# Tip a book out of the shelf with one finger (001 §6.3, 002 §V: the book grasp). The task
# is written by hand, as in the papers: the fingertip pad of f1 (straight, its 8 x 5 tactile
# pad facing down; f2 and f3 curled away) presses the top of the book behind its spine with
# f* = 10 N along Z
# (Sf = diag(0, 0, 1, 0, 0, 0)) while the hand moves toward the robot; friction at the pad
# tips the book about the bottom edge of its spine. The tactile quadrant rule aligns the
# pad with the top face as it tilts (one-finger grasp: the rotation about Z_H is free).
#
# Frames (object frame O = the bookshelf's bottom board; book_red's top face at O z = 1.09,
# its spine at O y = -0.14): G on the top face 45 mm behind the spine, Z_G down into the
# book, X_G along the finger into the shelf (+y of O); H on the f1 pad of the straight
# finger (ee (0.015, 0.025, 0.208): the pad site of physint_ros/models/panda_barrett.xml),
# Z_H = the pad normal (-x of ee), X_H along the finger (+z of ee), so HMG* = I.
# Measured choices (whole-task check and lockstep runs): the f3 pad needs the wrist rolled
# the other way, which puts panda_joint5 and panda_joint6 at their limits as the book tips;
# pressing 15 mm behind the spine, the pad slid off the tipping top edge at 4 deg, 45 mm
# behind it holds to the end. travel_joint 0.30 rad: the samples of the whole-task check
# (0.35 rad took panda_joint5 within 0.04 rad of its limit).
# Edge search (limits.free_edge_x_m, edge_room_x_m; GraspController._edge_step): the red
# book's left face (O x = -0.1175, the row's end: nothing beyond it) is a free edge; its
# right face is not (green stands 2 mm away, 10 mm taller). Landed on a top, the
# finger slides toward that face pressing 2 N until it falls off, then puts G back its
# planned 17.5 mm from the face felt, at most edge_room_x_m (33 mm: 2 mm short of the
# 35 mm book, so the footprint stays off green) from it. A robot-side grasp choice from
# the model's geometry, as the 45 mm behind the spine is: the world is unchanged.
# free_face_y_m: the spines' face (O y = -0.14, nothing in front of it), felt from beside
# when a landing meets nothing (GraspController._feel_step: G then goes its planned 45 mm
# behind it), never slid to (a slide toward the spine tipped green and the palm gave false
# support, measured).
# travel_turn_rad 0.30 (= travel_joint): the task ends when the book's turn, read as the
# task frame's rotation (the pad held flat on the tipping top by the quadrant rule turns
# with it; TaskController.turn_goal), is done as well as the hand's 80 mm: the pad creeps
# along the top (17 mm of the 80 under a 5 deg / 2 cm error) and the book stopped at
# 13-15 deg; a pad near the spine rocks over its edge and T turned 17 deg for the book's
# 13 (measured). 1.5 times the travel bounds the push. A task-side end condition: the
# book, its joint and the 15 deg check are unchanged.
# Success (DESIGN.md): the book tipped by at least 15 deg (its joint, ground truth).
name: book_grasp
description: tip the red book out of the shelf with one finger pressing on its top
objects:
  - {model: bookshelf, pose: {xyz: [0.85, 0.0, 0.0], rpy: [0, 0, -1.5708]}}
robot: {base: {xyz: [0, 0, 0.5], rpy: [0, 0, 0]}}
task:
  object: bookshelf
  part: book_red
  class: door
  action: push
  preshape: one_finger_precision
  hand: barrett
  hand_posture: one_finger_precision
  hand_joint_targets: {spread: 0.0, f1_prox: 0.0, f1_dist: 0.0, f2_prox: 2.4, f2_dist: 0.84,
                       f3_prox: 2.4, f3_dist: 0.84}
  hand_frame: {xyz: [0.015, 0.025, 0.208], R: [[0, 0, -1], [0, 1, 0], [1, 0, 0]]}
  grasp_frame: {xyz: [-0.10, -0.095, 1.09], R: [[0, 1, 0], [1, 0, 0], [0, 0, -1]]}
  HMG_star: {xyz: [0, 0, 0], R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
  Sc: [1, 1, 1, 1, 1, 0]
  task_frame: {xyz: [-0.10, -0.095, 1.09], R: [[0, 1, 0], [1, 0, 0], [0, 0, -1]]}
  v_ref: [-0.02, 0, 0, 0, 0, 0]          # toward the robot (-X_T), m/s
  f_ref: [0, 0, 10.0, 0, 0, 0]           # 10 N into the top face (002 §V)
  Sf: [0, 0, 1, 0, 0, 0]
  stiffness: [500, 500, 500, 20, 20, 20]
  limits: {force_cap_N: 15.0, torque_cap_Nm: 1.5, travel: 0.08, travel_joint: 0.30,
           travel_turn_rad: 0.30,
           timeout_s: 30.0, free_edge_x_m: -0.1175, edge_room_x_m: 0.033,
           free_face_y_m: -0.14}
  pregrasp_offset_m: 0.10
  pregrasp_frame: {xyz: [-0.10, -0.095, 1.19], R: [[0, 1, 0], [1, 0, 0], [0, 0, -1]]}
  approach: -Z_G
  direction: [0, -1, 0]
  sense_known: true
  gap: false
  size_class: large
  notes: ['hand-written book grasp (001 §6.3, 002 §V)']
perception_error: {rotation_deg: 0, translation_m: 0}
success: {joint: bookshelf/book_red, at_least: 0.2618}
timeout_s: 50

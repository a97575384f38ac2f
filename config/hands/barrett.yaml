# Barrett-like three-finger hand (001 Fig. 10; 002 §V) as the emulator builds it.
# Lengths in metres, angles in radians, poses in the flange frame `ee` unless stated.
# Joint convention: docs/conventions.md (0 = finger straight along the palm normal,
# positive = closing toward the palm axis).
name: barrett
finger_thickness: 0.025          # the gap test of the planner (DESIGN.md, Gap)
size_thresholds:                 # DESIGN.md, size classes
  elongated_ratio: 3.0
  compact_max: 0.08
  liftable_max: 0.30
  small_max: 0.06
mass: 1.2                        # kg of everything beyond the F/T sensor (palm + fingers)
center_of_mass: [0.0, 0.0, 0.085]  # in the ft_sensor frame (m), fingers straight
ft_sensor: {xyz: [0, 0, 0.03], rpy: [0, 0, 0]}
geometry:
  palm: {size: [0.09, 0.09, 0.08], center: [0, 0, 0.07]}     # palm box; surface at z = 0.11
  finger_base:                                               # proximal joint positions
    f1: [0.025, 0.025, 0.11]
    f2: [0.025, -0.025, 0.11]
    f3: [-0.030, 0.0, 0.11]
  proximal_length: 0.070
  distal_length: 0.056
  finger_width: 0.022
  pad: {rows: 8, cols: 5, pitch: 0.0045, stiffness_kpa_per_mm: 68.0}   # emulator-calibrated
joint_limits:
  spread: [0.0, 3.1416]
  prox: [-0.6, 2.44]            # extends 0.6 rad outward: the lift postures open over 5-8 cm boxes
                               # (the straight fingers leave 35 mm; panda_barrett.xml says why)
  dist: [0.0, 1.6]              # the model's range: hook_precision and one_finger_precision bend 1.57
# Ideal preshape -> Barrett posture (001 Fig. 10): pinch and lateral map to
# cylindrical_precision; every other ideal preshape has its own posture.
adaptor:
  hook_power: hook_power
  hook_precision: hook_precision
  cylindrical_power: cylindrical_power
  cylindrical_precision: cylindrical_precision
  one_finger_frontal: one_finger_frontal
  one_finger_precision: one_finger_precision
  pinch: cylindrical_precision
  lateral: cylindrical_precision
# Per-action overrides of the adaptor: a lift encloses a whole liftable box (5 cm cube,
# 8 cm deep box), wider than the 35 mm the cylindrical postures open to, and rests on a
# table that the straight fingers would hit. Lifts therefore use their own postures; every
# other action keeps the adaptor above (the knob, button and pick_place grasps unchanged).
action_adaptor:
  lift:
    cylindrical_precision: lift_precision
    cylindrical_power: lift_power
# Each posture: the preshape joint targets (set before the approach), the closing
# targets (where the fingers go when told to close; they stop on contact), and the hand
# frame EMH of the posture (Z = the direction the hand pushes / approaches).
postures:
  hook_power:        # palm on the part, fingers curled out of the way
    # This hand cannot flex its fingers backward and the office door leaves a 4 cm gap
    # behind its handle: fingers preshaped to hook behind the handle (or f3 folded across
    # the palm) hit the handle or the door during the approach. The Barrett hook power
    # here is therefore a palm push with every finger curled away (measured in the
    # lockstep and end-to-end door runs); the palm face is the contact, H sits on it.
    joints: {spread: 0.0, f1_prox: 2.3, f1_dist: 0.8, f2_prox: 2.3, f2_dist: 0.8, f3_prox: 2.3, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.11], rpy: [0, 0, 0]}
  hook_precision:    # fingertips of f1/f2 hooked at 90 degrees, contact on the tips
    joints: {spread: 0.0, f1_prox: 0.0, f1_dist: 1.57, f2_prox: 0.0, f2_dist: 1.57, f3_prox: 1.6, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.17], rpy: [0, 0, 0]}     # f1/f2 pads of the hooked tips
  cylindrical_power: # f1/f2 opposing f3, enveloping; H at the palm-fingertip polyhedron
    joints: {spread: 0.0, f1_prox: 0.3, f1_dist: 0.2, f2_prox: 0.3, f2_dist: 0.2, f3_prox: 0.3, f3_dist: 0.2}
    close: {f1_prox: 1.6, f1_dist: 0.84, f2_prox: 1.6, f2_dist: 0.84, f3_prox: 1.6, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.15], rpy: [0, 0, 0]}
  # Lift postures (action_adaptor.lift; listed between the two cylindrical postures, whose
  # proximals are near theirs, so a posture sweep in file order never swings 3 rad at once). Preshape: proximals extended outward to -0.6 rad
  # (the new joint range), distals straight, so the fingers splay clear of the box during
  # the approach from above. Close: each distal goes to (and stops at) the angle that makes
  # it parallel to the palm normal when its proximal reaches the box face, and the proximal
  # keeps closing until the pad feels the face (grasp controller: tactile contact), so the
  # pad lands flat on the vertical face. Contact angles (finger X offset of the inner face
  # = 0.07 sin(-prox) - 0.01 from the base): f1/f2 at x = +0.025, f3 at x = -0.030.
  lift_precision:    # small liftable (<= 6 cm): pads on the faces of a 5 cm cube
    # contact at prox -0.143 (f1/f2), -0.072 (f3); H at the box centre 10.5 cm below the
    # palm: box top 8 cm below the palm (clear of the prox links), fingertips 5 mm above
    # the table that the box stands on
    joints: {spread: 0.0, f1_prox: -0.6, f1_dist: 0.0, f2_prox: -0.6, f2_dist: 0.0, f3_prox: -0.6, f3_dist: 0.0}
    close: {f1_prox: 0.2, f1_dist: 0.143, f2_prox: 0.2, f2_dist: 0.143, f3_prox: 0.2, f3_dist: 0.072}
    hand_frame: {xyz: [0.0, 0.0, 0.215], rpy: [0, 0, 0]}
  lift_power:        # large liftable: fingers along the upper faces of an 8 cm deep box
    # contact at prox -0.365 (f1/f2), -0.290 (f3); H at the centre of a 12 cm tall box,
    # 13.5 cm below the palm: box top 7.5 cm below the palm (the splayed prox links pass
    # outside its edges), pads on the top 4.6 cm of the faces
    joints: {spread: 0.0, f1_prox: -0.6, f1_dist: 0.0, f2_prox: -0.6, f2_dist: 0.0, f3_prox: -0.6, f3_dist: 0.0}
    close: {f1_prox: 0.0, f1_dist: 0.365, f2_prox: 0.0, f2_dist: 0.365, f3_prox: 0.0, f3_dist: 0.290}
    hand_frame: {xyz: [0.0, 0.0, 0.245], rpy: [0, 0, 0]}
  cylindrical_precision:  # fingertips opposing; H at the fingertip centroid
    joints: {spread: 0.0, f1_prox: 0.2, f1_dist: 0.5, f2_prox: 0.2, f2_dist: 0.5, f3_prox: 0.2, f3_dist: 0.5}
    close: {f1_prox: 1.2, f1_dist: 0.84, f2_prox: 1.2, f2_dist: 0.84, f3_prox: 1.2, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.19], rpy: [0, 0, 0]}     # pad centroid of the preshape
  one_finger_frontal:     # f3 straight, f1/f2 closed away; H at the f3 fingertip end
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 0.0}
    close: {}
    hand_frame: {xyz: [-0.030, 0.0, 0.236], rpy: [0, 0, 0]}
  one_finger_precision:   # f3 bent at the distal joint; H on its pad, Z out of the pad
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 1.57}
    close: {}
    hand_frame: {xyz: [-0.002, 0.0, 0.19], rpy: [0, 0, 0]}  # back face of the bent f3 distal

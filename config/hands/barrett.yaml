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
  prox: [0.0, 2.44]
  dist: [0.0, 1.6]              # the model's range: hook_precision and one_finger_precision bend 1.57
# Ideal preshape -> Barrett posture(s) (001 Fig. 10): pinch and lateral map to
# cylindrical precision; every other ideal preshape has its own posture. A list gives
# alternatives in preference order: the planner takes the first one whose capabilities
# (contact, opening, depth, reach_behind below; core/hands.py Posture.misfit) fit the part
# and the task, and rejects the grasp with every reason when none does. Measured on the
# emulated hand (physint_ros/models/panda_barrett.xml): straight fingers leave 33-35 mm
# between the f1/f2 pads and f3 and the fingers cannot bend backward, so no Barrett
# posture encloses a part wider than that.
adaptor:
  # The palm push serves faces the palm can reach (the door handle's upper face); a bar
  # pulled away from its parent (a drawer pull: G on the face toward the drawer) needs the
  # hand behind the bar, which only the pull hook (distal links hooked into the gap) does.
  hook_power: [hook_power, pull_hook]
  hook_precision: hook_precision
  cylindrical_power: cylindrical_power
  cylindrical_precision: cylindrical_precision
  one_finger_frontal: one_finger_frontal
  one_finger_precision: one_finger_precision
  pinch: cylindrical_precision
  # Lateral (DESIGN.md: a protruding compact button with a gap, a knob, a slider of
  # unknown sense). The Barrett hand has no thumb to press against the side of an index,
  # so it encloses the part between f1/f2 and f3 when the part fits the 33 mm opening;
  # a wider part (the 40 mm mushroom cap, the 40 mm knob) cannot be enclosed, and what the
  # lateral grasp was for must be done by a push: a fingertip presses a button (one finger
  # frontal: the task is a force along the approach axis), the palm face presses a knob
  # and turns it by friction (a point contact carries no torque about its normal).
  lateral: [cylindrical_precision, one_finger_frontal, palm_press]
# Each posture: the preshape joint targets (set before the approach), the closing
# targets (where the fingers go when told to close; they stop on contact), and the hand
# frame EMH of the posture (Z = the direction the hand pushes / approaches).
postures:
  hook_power:        # palm on the part, fingers curled out of the way
    contact: face      # no reach_behind: the palm cannot get between a part and its parent
    # This hand cannot flex its fingers backward and the office door leaves a 4 cm gap
    # behind its handle: fingers preshaped to hook behind the handle (or f3 folded across
    # the palm) hit the handle or the door during the approach. The Barrett hook power
    # here is therefore a palm push with every finger curled away (measured in the
    # lockstep and end-to-end door runs); the palm face is the contact, H sits on it.
    joints: &curled {spread: 0.0, f1_prox: 2.3, f1_dist: 0.8, f2_prox: 2.3, f2_dist: 0.8, f3_prox: 2.3, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.11], rpy: [0, 0, 0]}
  pull_hook:         # hook power behind a part (a drawer's bar pull), from the distal links
    # f1/f2 proximal straight along the palm normal, distal bent 90 degrees toward -x of
    # ee: the distal pads (ee (-0.003, +-0.025, 0.17), measured) face back toward the palm;
    # f3 curled away as in the palm push. The part sits between the palm (z = 0.11) and
    # the pads, under the proximal links (their inner faces at ee x = 0.015): pulling the
    # hand pushes the pads onto the part's far face, so Z_H = -z of ee (rpy: pi about x;
    # X_H = x of ee, the side the proximal links are on: the hook opens toward -X_H, and the
    # pre-grasp must be on +X_H). The distal links (20 mm thick) go into the gap behind.
    contact: hook
    opening: 0.036     # along X_H, centred on H: 18 mm to the proximal links' inner faces
    depth: 0.060       # along Z_H: palm face to the pads
    reach_behind: 0.025  # the distal links' 20 mm plus 5 mm clearance
    joints: {spread: 0.0, f1_prox: 0.0, f1_dist: 1.57, f2_prox: 0.0, f2_dist: 1.57, f3_prox: 2.3, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [-0.003, 0.0, 0.17], rpy: [3.14159265, 0, 0]}
  palm_press:        # the palm face pressed on a part's front face (a knob: press and turn)
    # The curled fingers of the palm push; the 90 mm palm covers the part's face, so
    # the box-box contact has several points and friction carries a torque about the
    # normal (robot geoms condim 4).
    contact: face
    joints: *curled
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.11], rpy: [0, 0, 0]}
  hook_precision:    # fingertips of f1/f2 hooked at 90 degrees, contact on the tips
    joints: {spread: 0.0, f1_prox: 0.0, f1_dist: 1.57, f2_prox: 0.0, f2_dist: 1.57, f3_prox: 1.6, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.17], rpy: [0, 0, 0]}     # f1/f2 pads of the hooked tips
  cylindrical_power: # f1/f2 opposing f3, enveloping; H at the palm-fingertip polyhedron
    contact: enclose
    opening: 0.033     # the aperture with straight fingers (grasp_selection/hand_geometry.py)
    joints: {spread: 0.0, f1_prox: 0.3, f1_dist: 0.2, f2_prox: 0.3, f2_dist: 0.2, f3_prox: 0.3, f3_dist: 0.2}
    close: {f1_prox: 1.6, f1_dist: 0.84, f2_prox: 1.6, f2_dist: 0.84, f3_prox: 1.6, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.15], rpy: [0, 0, 0]}
  cylindrical_precision:  # fingertips opposing; H at the fingertip centroid
    contact: enclose
    opening: 0.033     # the aperture with straight fingers (grasp_selection/hand_geometry.py)
    joints: {spread: 0.0, f1_prox: 0.2, f1_dist: 0.5, f2_prox: 0.2, f2_dist: 0.5, f3_prox: 0.2, f3_dist: 0.5}
    close: {f1_prox: 1.2, f1_dist: 0.84, f2_prox: 1.2, f2_dist: 0.84, f3_prox: 1.2, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.19], rpy: [0, 0, 0]}     # pad centroid of the preshape
  one_finger_frontal:     # f3 straight, f1/f2 closed away; H at the f3 fingertip end
    contact: point
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 0.0}
    close: {}
    hand_frame: {xyz: [-0.030, 0.0, 0.236], rpy: [0, 0, 0]}
  one_finger_precision:   # f3 bent at the distal joint; H on its pad, Z out of the pad
    contact: point
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 1.57}
    close: {}
    hand_frame: {xyz: [-0.002, 0.0, 0.19], rpy: [0, 0, 0]}  # back face of the bent f3 distal

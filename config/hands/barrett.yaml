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
center_of_mass: [0.0, 0.0, 0.085]  # in the ft_sensor frame (m), fingers straight; postures give their own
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
# The fingers splayed outward (the lift postures' proximal range): a regrasp opens to this
# before the hand turns or moves round a part it let go (straight fingers leave 4.5 mm
# each side of a 2.6 cm block, and a 9 deg turn dragged it round, measured)
splay: {f1_prox: -0.6, f2_prox: -0.6, f3_prox: -0.6}
joint_limits:
  spread: [0.0, 3.1416]
  prox: [-0.6, 2.44]            # extends 0.6 rad outward: the lift postures open over 5-8 cm boxes
                               # (the straight fingers leave 35 mm; panda_barrett.xml says why)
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
  # Pushes along a parent face (a sliding door's handle strip, a slider): the hooked tips
  # of hook precision and the bent f3 of one-finger precision push along the flange axis,
  # which puts the flange beside the part on the push line, out of the Panda's reach for
  # a door edge 0.36 m to the side (whole-task check, sliding_door, slider_move); the
  # side push faces the parent and pushes sideways with the f3 tip. The whole-task check
  # takes the first alternative the arm can carry out.
  hook_precision: [hook_precision, side_push, side_push_low]
  cylindrical_power: cylindrical_power
  # The crossed fingertips of cylindrical precision reach 31 mm past H: a part standing
  # on its parent with less room than that (a 12 mm handle strip with no gap) is pinched
  # by the straight fingertips instead, a precision grasp with a positive opening.
  cylindrical_precision: [cylindrical_precision, tip_pinch]
  one_finger_frontal: one_finger_frontal
  one_finger_precision: [one_finger_precision, side_push, side_push_low]
  pinch: [cylindrical_precision, tip_pinch]
  # Lateral (DESIGN.md: a protruding compact button with a gap, a knob, a slider of
  # unknown sense). The Barrett hand has no thumb to press against the side of an index,
  # so it encloses the part between f1/f2 and f3 when the part fits the 33 mm opening;
  # a wider part (the 40 mm mushroom cap, the 40 mm knob) cannot be enclosed, and what the
  # lateral grasp was for is done by a push of the f3 tip's end face (one finger frontal):
  # a button is pressed along the approach axis, a knob is pressed and turned by friction
  # on its face (f* along the approach axis). A palm press would carry more torque, but
  # it needs the flange horizontal at the panel, which the Panda on the 0.5 m pedestal
  # reaches only with its wrist flipped (panda_joint5 near +-2.5 rad: the reaching
  # differential IK from the ready pose stalls with panda_joint6 at its limit, measured).
  lateral: [cylindrical_precision, tip_pinch, one_finger_frontal]
# One grasp turns a part at most this much (rad): the hand must then let go and regrasp,
# which the planner does not plan. Measured (pinocchio IK, knob_turn, one_finger_frontal):
# the wrist follows a turn about the knob axis for 150 degrees in the + sense of the
# knob; the task controller ends a turn at 1.5x the planned travel (turn_travel_margin), so
# a quarter turn per grasp (135 degrees of hand rotation) stays inside it.
max_turn_rad: 1.5708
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
    contact: face      # no reach_behind: the palm cannot get between a part and its parent
    # This hand cannot flex its fingers backward and the office door leaves a 4 cm gap
    # behind its handle: fingers preshaped to hook behind the handle (or f3 folded across
    # the palm) hit the handle or the door during the approach. The Barrett hook power
    # here is therefore a palm push with every finger curled away (measured in the
    # lockstep and end-to-end door runs); the palm face is the contact, H sits on it.
    # The pushing face is the palm's 9 x 9 cm (geometry.palm), H on its centre: centred on
    # the handle it comes 5 mm from the door face, less than the believed pose's error, so
    # the planner slides G (the push point) toward the palm's edge (contact_patch).
    contact_patch: [0.09, 0.09]
    joints: {spread: 0.0, f1_prox: 2.3, f1_dist: 0.8, f2_prox: 2.3, f2_dist: 0.8, f3_prox: 2.3, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.11], rpy: [0, 0, 0]}
    center_of_mass: [-0.0056, 0.0, 0.0386]   # measured on the model (F/T gravity compensation)
  pull_hook:         # hook power behind a part (a drawer's bar pull), from the distal links
    # f1/f2 proximal straight along the palm normal, distal bent 30 degrees toward -x of
    # ee, f3 curled away as in the palm push. The distal pads (ee (0.0023, +-0.025,
    # 0.1992), normal (-0.866, 0, -0.5), measured on the model) face back toward the palm:
    # Z_H = the pad normal (the direction the pads push when the hand pulls), X_H = the
    # side of the proximal links (the hook opens toward -X_H, so the pre-grasp must be on
    # +X_H), Y_H = -y of ee. At the grasp the flange points 60 degrees down toward the part
    # and the distal links hang straight down into the gap behind it.
    # Why 30 degrees (pinocchio IK, drawer_pull, Panda on the 0.5 m pedestal): a 90-degree
    # distal hook holds the flange horizontal, which puts the wrist at the shoulder
    # (panda_joint5 near -2.5 rad, panda_joint6 at its limit: the approach stalls); with
    # 45 degrees (flange 45 degrees down) the hand loses reach after 0.3 m of pull
    # (panda_joint4 at its limit: "lost contact" at 0.34 m); with 30 degrees the whole
    # 0.35 m of the drawer is in reach (panda_joint4 >= -2.74 rad).
    # In H (measured): distal links X in [-0.028, 0.028], Z in [-0.020, 0] (pads on Z = 0);
    # proximal links from X = 0.023 up; the palm from X = 0.054 up. So the part must be at
    # most 46 mm high along X_H, and 20 mm of fingers go into the clearance behind it.
    contact: hook
    opening: 0.044     # along X_H, centred on H: 23 mm to the proximal links' inner faces
    reach_behind: 0.025  # the distal links' 20 mm plus 5 mm clearance
    joints: {spread: 0.0, f1_prox: 0.0, f1_dist: 0.5236, f2_prox: 0.0, f2_dist: 0.5236, f3_prox: 2.3, f3_dist: 0.8}
    close: {}
    # H sits 5 mm in front of the pads along Z_H, so at the grasp pose the pads clear the
    # part's far face by 5 mm on the way down (with H on the pads the distal tips catch
    # the bar's top edge: 20 N, 35 mm above the grasp, measured); the guarded overtravel
    # along +Z_H then brings the pads onto the face (contact ends it).
    hand_frame: {xyz: [-0.0020, 0.0, 0.1967], rpy: [3.14159265, 1.0472, 0]}
    center_of_mass: [0.0040, 0.0, 0.0691]   # measured on the model (F/T gravity compensation)
  tip_pinch:              # f1 and f2 spread to face each other, their tips pinch a part
    # (listed after the curled postures: a posture sweep in file order moves f3 < 3 rad)
    # Spread 90 degrees: the f1 and f2 pads (ee y = +-0.015) face each other 30 mm apart,
    # f3 curled away, tips at ee z = 0.236. A two-finger pinch is symmetric (f1 + f2
    # against the lone f3 pushed a pinched strip sideways at 2:1 and it slipped out,
    # measured on sliding_door_unknown_sense). H between the tips 6 mm from their ends
    # (ee (0.025, 0, 0.230)), X_H = the closing axis (+y of ee): a part standing on its
    # parent face with no gap (a 12 mm handle strip) is pinched near the tips while they
    # reach the parent face. The strip overlaps only the last 6 mm of the tips, short of
    # the taxels (they start 10 mm from the tip): the fingers stop on stall, then squeeze.
    contact: enclose
    opening: 0.030
    tips_past_h: 0.006
    joints: {spread: 1.5708, f1_prox: 0.0, f1_dist: 0.0, f2_prox: 0.0, f2_dist: 0.0, f3_prox: 2.4, f3_dist: 0.84}
    close: {f1_prox: 0.5, f1_dist: 0.2, f2_prox: 0.5, f2_dist: 0.2}
    hand_frame: {xyz: [0.025, 0.0, 0.230], rpy: [0, 0, 1.5707963]}
    center_of_mass: [0.0049, 0.0, 0.0690]    # subtree of the palm in this posture (MuJoCo)
  hook_precision:    # fingertips of f1/f2 hooked at 90 degrees, contact on the tips
    joints: {spread: 0.0, f1_prox: 0.0, f1_dist: 1.57, f2_prox: 0.0, f2_dist: 1.57, f3_prox: 1.6, f3_dist: 0.8}
    close: {}
    hand_frame: {xyz: [0.0, 0.0, 0.17], rpy: [0, 0, 0]}     # f1/f2 pads of the hooked tips
    center_of_mass: [0.0053, 0.0, 0.0715]   # measured on the model (F/T gravity compensation)
  cylindrical_power: # f1/f2 opposing f3, enveloping; H at the palm-fingertip polyhedron
    contact: enclose
    opening: 0.033     # the aperture with straight fingers (grasp_selection/hand_geometry.py)
    joints: {spread: 0.0, f1_prox: 0.3, f1_dist: 0.2, f2_prox: 0.3, f2_dist: 0.2, f3_prox: 0.3, f3_dist: 0.2}
    close: {f1_prox: 1.6, f1_dist: 0.84, f2_prox: 1.6, f2_dist: 0.84, f3_prox: 1.6, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.15], rpy: [0, 0, 0]}
    center_of_mass: [-0.0029, 0.0, 0.0834]   # measured on the model (F/T gravity compensation)
  # Lift postures (action_adaptor.lift; listed between the two cylindrical postures, whose
  # proximals are near theirs, so a posture sweep in file order never swings 3 rad at once). Preshape: proximals extended outward to -0.6 rad
  # (the new joint range), distals straight, so the fingers splay clear of the box during
  # the approach from above. Close: each distal goes to (and stops at) the angle that makes
  # it parallel to the palm normal when its proximal reaches the box face, and the proximal
  # keeps closing until the pad feels the face (grasp controller: tactile contact), so the
  # pad lands flat on the vertical face. Contact angles (finger X offset of the inner face
  # = 0.07 sin(-prox) - 0.01 from the base): f1/f2 at x = +0.025, f3 at x = -0.030.
  lift_precision:    # small liftable (<= 6 cm): pads on the faces of a 5 cm cube
    contact: enclose
    opening: 0.10      # the proximal links' inner faces at -0.6 rad end 117 mm apart
    # contact at prox -0.143 (f1/f2), -0.072 (f3); H at the box centre 10.5 cm below the
    # palm: box top 8 cm below the palm (clear of the prox links), fingertips 5 mm above
    # the table that the box stands on
    joints: {spread: 0.0, f1_prox: -0.6, f1_dist: 0.0, f2_prox: -0.6, f2_dist: 0.0, f3_prox: -0.6, f3_dist: 0.0}
    close: {f1_prox: 0.2, f1_dist: 0.143, f2_prox: 0.2, f2_dist: 0.143, f3_prox: 0.2, f3_dist: 0.072}
    hand_frame: {xyz: [0.0, 0.0, 0.215], rpy: [0, 0, 0]}
  lift_power:        # large liftable: fingers along the upper faces of an 8 cm deep box
    contact: enclose
    opening: 0.10      # the proximal links' inner faces at -0.6 rad end 117 mm apart
    # contact at prox -0.365 (f1/f2), -0.290 (f3); H at the centre of a 12 cm tall box,
    # 13.5 cm below the palm: box top 7.5 cm below the palm (the splayed prox links pass
    # outside its edges), pads on the top 4.6 cm of the faces
    joints: {spread: 0.0, f1_prox: -0.6, f1_dist: 0.0, f2_prox: -0.6, f2_dist: 0.0, f3_prox: -0.6, f3_dist: 0.0}
    close: {f1_prox: 0.0, f1_dist: 0.365, f2_prox: 0.0, f2_dist: 0.365, f3_prox: 0.0, f3_dist: 0.290}
    hand_frame: {xyz: [0.0, 0.0, 0.245], rpy: [0, 0, 0]}
  cylindrical_precision:  # fingertips opposing; H at the fingertip centroid
    contact: enclose
    opening: 0.033     # the aperture with straight fingers (grasp_selection/hand_geometry.py)
    tips_past_h: 0.031 # the crossed tips at ee z = 0.221 (prox 0.2 + dist 0.5 rad), H at 0.19
    joints: {spread: 0.0, f1_prox: 0.2, f1_dist: 0.5, f2_prox: 0.2, f2_dist: 0.5, f3_prox: 0.2, f3_dist: 0.5}
    close: {f1_prox: 1.2, f1_dist: 0.84, f2_prox: 1.2, f2_dist: 0.84, f3_prox: 1.2, f3_dist: 0.84}
    hand_frame: {xyz: [0.0, 0.0, 0.19], rpy: [0, 0, 0]}     # pad centroid of the preshape
    center_of_mass: [-0.0025, 0.0, 0.0835]   # measured on the model (F/T gravity compensation)
  one_finger_frontal:     # f3 pushes with its tip, f1/f2 closed away; H at the f3 tip end
    # f3 bent 60 degrees at the proximal joint (toward +x of ee), distal straight: the tip
    # end face (ee (0.0791, 0, 0.173), measured) pushes along Z_H = (0.866, 0, 0.5) of ee,
    # so the flange points 60 degrees away from the push. Measured on the 0.5 m pedestal
    # (button_push): with f3 straight the flange is horizontal at the mushroom button and
    # panda_joint6 sits at its limit (3.73 rad), so the push stalls at 4.6 N of its 5 N.
    # In H every other part of the hand is at Z <= -0.056 (behind the tip).
    # The contact is the tip's 22 x 20 mm end face: a box face on the part's face (several
    # contact points, robot geoms condim 4), so pressed on a knob it turns it by friction
    # (about 0.08 N m at 6 N against the knob's 0.02 N m).
    contact: face
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 1.0472, f3_dist: 0.0}
    close: {}
    hand_frame: {xyz: [0.0791, 0.0, 0.173], rpy: [0, 1.0472, 0]}
    center_of_mass: [-0.0019, 0.0, 0.0485]   # measured on the model (F/T gravity compensation)
  side_push:         # f3 straight toward the parent face, pushing sideways with its tip
    # The palm faces the parent; f1/f2 are curled away, f3 points at the parent face and
    # pushes along +x of ee (its pad side) with the last 8 mm of the distal link (the pad's
    # taxels start 10 mm from the tip: a side push of a 12 mm strip is an F/T-only
    # contact). H on that side 4 mm from the tip end (ee (-0.02, 0, 0.232)), Z_H = +x of
    # ee, X_H = +z of ee (along the finger, toward the parent face: the grasp frame rule
    # signs X_G toward it), so the tip reaches 4 mm past H (reach_past_h): the planner
    # keeps it 3 mm off the parent face.
    contact: point
    reach_past_h: 0.004
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 0.0}
    close: {}
    hand_frame: {xyz: [-0.02, 0.0, 0.232], rpy: [3.14159265, -1.57079633, 0]}
    center_of_mass: [-0.0097, 0.0, 0.0530]   # subtree of the palm in this posture (MuJoCo)
  side_push_low:     # the same side push with f3 bent 60 degrees, the flange tilted down
    # f3 bent 60 degrees at the proximal joint as in one_finger_frontal, pushing with the
    # side face of its tip (+y of ee: the finger's width, no taxels) instead of its end:
    # the finger points at the parent face while the flange points 60 degrees below it.
    # Measured (whole-task check, slider_move): the straight side push needs the flange
    # horizontal 0.42 m above the base and 0.43 m out, where panda_joint5 ends within
    # 0.01-0.04 rad of its limit over the slider's travel. H on that side face 4 mm from
    # the tip end (ee (0.0756, 0.011, 0.171)); Z_H = +y of ee, X_H along the finger
    # ((0.866, 0, 0.5) of ee, toward the parent face), so the tip reaches 4 mm past H.
    contact: point
    reach_past_h: 0.004
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 1.0472, f3_dist: 0.0}
    close: {}
    hand_frame: {xyz: [0.0756, 0.011, 0.171], rpy: [-1.57079633, -0.52359878, 0]}
    center_of_mass: [-0.0019, 0.0, 0.0485]   # as one_finger_frontal (the same joints)
  one_finger_precision:   # f3 bent at the distal joint; H on its pad, Z out of the pad
    contact: face      # the back face of the bent distal link
    joints: {spread: 0.0, f1_prox: 2.4, f1_dist: 0.84, f2_prox: 2.4, f2_dist: 0.84, f3_prox: 0.0, f3_dist: 1.57}
    close: {}
    hand_frame: {xyz: [-0.002, 0.0, 0.19], rpy: [0, 0, 0]}  # back face of the bent f3 distal
    center_of_mass: [-0.0081, 0.0, 0.0515]   # measured on the model (F/T gravity compensation)

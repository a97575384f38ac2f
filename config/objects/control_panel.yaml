# A wall-mounted control panel: a flush push button, a protruding (mushroom) button, a knob
# and a slider (001 Fig. 12 classes button, knob, slider). Object frame O = the panel's box
# centre; O's -y face is the front, turned toward the robot (base at world (0, 0, 0.5)) by
# the yaw of -90 degrees: O (x, y, z) is world (0.70 + y, -x, 1.00 + z).
#
# Buttons press along +y of their frame (into the panel) from 0, their lower limit, and
# spring back (spring, rest 0). The flush button's box is sunk 2 mm into the panel and stands
# 6 mm proud: no gap for fingers, so one-finger frontal. The mushroom button's cap stands
# 30 mm off the panel on a stem that is not modelled (a gap, compact: lateral). The knob turns
# about -y of its frame (the axis toward the robot: + is counter-clockwise seen from the
# front) through 270 degrees; the slider runs 10 cm along +x in its slot, starting at its
# left end (0 = lower limit, so the sense is known: one-finger precision pushes it).
name: control_panel
description: panel with a flush button, a mushroom button, a knob and a slider
pose: {xyz: [0.70, 0.0, 0.0], rpy: [0, 0, -1.5708]}
parts:
  - name: panel
    size: [0.40, 0.05, 0.30]
    pose: {xyz: [0, 0, 1.0], rpy: [0, 0, 0]}
    dynamics: {mass: 5.0}
  - name: flush_button
    parent: panel
    size: [0.03, 0.008, 0.03]
    pose: {xyz: [-0.12, -0.027, 0.06], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [0, 1, 0], range: [0, 0.005]}
    dynamics: {spring: 400.0, rest: 0.0, damping: 0.5, mass: 0.01, stop_stiffness: 20000.0}
  - name: mushroom_button
    parent: panel
    size: [0.04, 0.02, 0.04]
    pose: {xyz: [-0.02, -0.065, 0.06], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [0, 1, 0], range: [0, 0.008]}
    dynamics: {spring: 600.0, rest: 0.0, damping: 0.8, mass: 0.03, stop_stiffness: 20000.0}
  - name: knob
    parent: panel
    size: [0.04, 0.025, 0.04]
    pose: {xyz: [0.10, -0.0375, 0.06], rpy: [0, 0, 0]}
    joint: {type: revolute, axis: [0, -1, 0], range: [0, 4.71]}
    dynamics: {friction: 0.02, damping: 0.005, mass: 0.03}
  - name: slider
    parent: panel
    size: [0.015, 0.02, 0.025]
    pose: {xyz: [-0.08, -0.035, -0.08], rpy: [0, 0, 0]}
    joint: {type: prismatic, axis: [1, 0, 0], range: [0, 0.10]}
    dynamics: {friction: 0.3, damping: 1.0, mass: 0.02}

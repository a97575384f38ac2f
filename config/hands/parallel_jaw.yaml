# A parallel-jaw gripper (001 §6.2.2): every ideal preshape maps to its one precision
# posture. Used by the planner; the emulator builds only the Barrett-like hand.
name: parallel_jaw
finger_thickness: 0.015
size_thresholds: {elongated_ratio: 3.0, compact_max: 0.08, liftable_max: 0.30, small_max: 0.06}
mass: 0.9
center_of_mass: [0.0, 0.0, 0.06]
ft_sensor: {xyz: [0, 0, 0.03], rpy: [0, 0, 0]}
adaptor:
  hook_power: precision
  hook_precision: precision
  cylindrical_power: precision
  cylindrical_precision: precision
  one_finger_frontal: precision
  one_finger_precision: precision
  pinch: precision
  lateral: precision
postures:
  precision:
    joints: {jaw: 0.08}
    close: {jaw: 0.0}
    hand_frame: {xyz: [0.0, 0.0, 0.14], rpy: [0, 0, 0]}

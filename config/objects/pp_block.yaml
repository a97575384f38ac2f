# Pick-and-place scenario (config/scenarios/pick_place.yaml): a standing wooden block on the
# work table (gs_table, top at z = 0.50). O = the block centre, axes parallel to the world.
# Sized for the emulated Barrett (physint_ros/models/panda_barrett.xml), measured in the
# lockstep loop (test_lockstep_pick_place):
# - 2.6 cm across the closing axis: fits the synthesiser's 3 cm aperture and the 3.5 cm gap
#   between the straight fingers' inner faces (f1/f2 at ee x = +0.015, f3 at -0.020);
# - 6 cm along the spread axis: f1 and f2 (ee y = +-0.025, 2.2 cm wide) both land on the
#   face; a 2.8 cm face fits exactly between them and they close past it;
# - 14 cm high: the open (straight, 12.6 cm) fingers of a grasp from above (palm 0.3 cm
#   above the top in the power grasp, 1 cm in the precision one) keep their tips 1.7-2.4 cm
#   clear of the table (a 12 cm block puts them
#   into the table top, the hand presses on it while closing and the lift reads that
#   release as an unexpected contact).
name: pp_block
description: standing 2.6 x 6 x 14 cm block (fits the Barrett between f1/f2 and f3) to pick and place
pose: {xyz: [0.55, -0.25, 0.57], rpy: [0, 0, 0]}
parts:
  - name: block
    size: [0.026, 0.06, 0.14]
    class: liftable
    dynamics: {mass: 0.12}

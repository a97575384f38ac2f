# Pick-and-place scenario (config/scenarios/pick_place.yaml): a standing wooden block on the
# work table (gs_table, top at z = 0.50). O = the block centre, axes parallel to the world.
# Tall enough (12 cm) that a grasp from above with the Barrett fingertip pads at its centre
# keeps the fingertips (about 3.5 cm below the pads in the preshape) clear of the table;
# a flat bar such as gs_tee_object (2.8 cm high) puts them into the table top.
name: pp_block
description: standing 2.8 x 2.8 x 12 cm block (fits the 3 cm Barrett aperture) to pick and place
pose: {xyz: [0.55, -0.25, 0.56], rpy: [0, 0, 0]}
parts:
  - name: block
    size: [0.028, 0.028, 0.12]
    class: liftable
    dynamics: {mass: 0.12}

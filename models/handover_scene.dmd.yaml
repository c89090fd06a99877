# The static scenery of the hand-over scene (world frame z up, SI units).
# The two arms are added by drake_handover.world from `world.arm_model` and
# welded at `world.left_arm` / `world.right_arm` (default x = 0.1 m, y = +/-0.4 m,
# facing +x); the box is generated from `world.box_size/box_mass`.
directives:
- add_model:
    name: floor
    file: package://drake_handover/floor.sdf
- add_weld:
    parent: world
    child: floor::floor
- add_model:
    name: table
    file: package://drake_handover/table.sdf
# The table stands in front of the robots: its top spans x in [0.35, 0.95],
# y in [-0.5, 0.5], upper surface at z = 0.30 m.
- add_weld:
    parent: world
    child: table::table
    X_PC:
      translation: [0.65, 0.0, 0.0]

# The dual-arm world (issue 3): two iiwa14-class arms hold a posture under
# gravity compensation while the person carries the 0.4 m box toward them,
# and the mocap samples the box's grab points.
#   drake-handover run scenarios/world.yaml            # headless, fast
#   drake-handover run scenarios/world.yaml --meshcat  # live, real time
#   drake-handover run scenarios/world.yaml --html results/world.html
kind: world
seed: 0
duration_s: 4.0
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
world:
  arm_model: package://drake_handover/iiwa14/iiwa14.urdf
  directives: package://drake_handover/handover_scene.dmd.yaml
  left_arm:
    xyz: [0.1, 0.4, 0.0]
    rpy_deg: [0.0, 0.0, 0.0]
    q0: [0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  right_arm:
    xyz: [0.1, -0.4, 0.0]
    rpy_deg: [0.0, 0.0, 0.0]
    q0: [-0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  box_size: [0.3, 0.4, 0.3]
  box_mass: 1.5
  box_xyz: [1.6, 0.0, 1.0]
  pad_friction: 1.0
  box_friction: 1.0
  friction: 0.5
  pad_hydroelastic_modulus: 2.0e+6
  box_hydroelastic_modulus: 1.0e+7
  hunt_crossley_dissipation: 10.0
  point_stiffness: 1.0e+5
  hold_stiffness: 100.0
  hold_damping: 20.0
  place_target_xy: [0.68, 0.0]
operator:
  enabled: true
mocap:
  rate_hz: 240.0
  noise_std: 0.001
  marker_offset: 0.17
visualization:
  realtime_rate: 1.0
  publish_period_s: 0.03125
  show_contacts: true

# The take-back (issue 13): the robots hold the box at a presentation pose,
# a person reaches in, takes hold and lifts it away; the robots feel it
# without a force sensor (momentum observer + mocap, P(share <= f)), let
# go, open along the pads' normals, confirm contact is gone and retreat.
#   drake-handover run scenarios/takeback.yaml --out results/takeback
#   drake-handover montecarlo scenarios/takeback.yaml --seeds 50
kind: takeback
seed: 0
duration_s: 5.0
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
world:
  box_size: [0.3, 0.4, 0.3]
  box_mass: 1.5
  box_xyz: [0.7, 0.0, 0.7]
  pad_friction: 1.0
  box_friction: 1.0
  pad_hydroelastic_modulus: 2.0e+6
  box_hydroelastic_modulus: 1.0e+7
  hunt_crossley_dissipation: 10.0
planner:
  standoff: 0.005
operator:
  enabled: true
  sway_amplitude: 0.002
  sway_yaw_deg: 0.2
grasp:
  min_normal_force: 2.0
  max_normal_force: 150.0
  friction_margin: 0.3
  torsion_coefficient: 0.01
  cop_limits: [0.02, 0.02]
  cone: socp
confidence:
  window: 15
  # Per-pad contact tolerance: above the box's sag in the grasp (~4 mm).
  delta: 0.008
takeback:
  reach_start_s: 1.0
  hesitation_duration_s: [0.8, 1.5]

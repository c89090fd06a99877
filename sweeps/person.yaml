# The person's variability (issue 20, item 6): where the person stops, how
# fast they come, how the box is turned, and a box heavier or more slippery
# than the controller was told.  The planner is told only its prior,
# planner.intercept_xyz = [0.6, 0, 0.7]; each cell moves where the person
# actually stops (operator.handover_xyz, drawn +-2 cm around it per seed).
#   drake-handover montecarlo scenarios/handover.yaml --seeds 20 \
#       --sweep sweeps/person.yaml --workers 2 --out results/person
rules: [posterior_hysteresis]
axes:
- name: stop_x
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.45, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: -7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.525, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.675, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +12 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.72, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.75, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
- name: stop_y
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, -0.15, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: -7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, -0.075, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.075, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.15, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
- name: stop_z
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.55], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: -7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.625], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +7.5 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.775], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.85], handover_half_extent: [0.02, 0.02, 0.02]}}"}
# Anywhere in a +-15 cm box around the prior (part of it, high and far
# out, is beyond the arms' reach: those runs end "out of reach").
- name: stop_anywhere
  values:
  - {label: +-15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.7], handover_half_extent: [0.15, 0.15, 0.15]}}"}
- name: approach
  values:
  - {label: 1.0 s, override: "operator: {approach_duration_s: 1.0}"}
  - {label: 4.0 s, override: "operator: {approach_duration_s: 4.0}"}
- name: yaw
  values:
  - {label: -25 deg, override: "operator: {handover_yaw_deg: -25.0}"}
  - {label: +25 deg, override: "operator: {handover_yaw_deg: 25.0}"}
# The controller starts from grasp.object_mass 1.5 kg and the nominal
# friction whatever the box is.
- name: mass
  values:
  - {label: 0.5 kg, override: "{world: {box_mass: 0.5}, grasp: {object_mass: 1.5}}"}
  - {label: 3 kg, override: "{world: {box_mass: 3.0}, grasp: {object_mass: 1.5}}"}
  - {label: 4.5 kg, override: "{world: {box_mass: 4.5}, grasp: {object_mass: 1.5}}"}
  - {label: 6 kg, override: "{world: {box_mass: 6.0}, grasp: {object_mass: 1.5}}"}
- name: friction
  values:
  - {label: "0.4", override: "{world: {pad_friction: 0.4, box_friction: 0.4}, grasp: {friction: 1.0}}"}
  - {label: "0.7", override: "{world: {pad_friction: 0.7, box_friction: 0.7}, grasp: {friction: 1.0}}"}
  - {label: "1.0", override: "{world: {pad_friction: 1.0, box_friction: 1.0}, grasp: {friction: 1.0}}"}

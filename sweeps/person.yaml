# The person's variability: the extremes of each axis, on the same seeds.
# Where the person stops (operator.handover_xyz, drawn +-2 cm around the
# cell's point; the planner is told only its prior planner.intercept_xyz =
# [0.6, 0, 0.7]), anywhere within +-15 cm, how fast they come, how the box
# is turned, and a box lighter, heavier or more slippery than the
# controller's priors (grasp.object_mass 1.5 kg, grasp.friction 1.0).
#   drake-handover montecarlo scenarios/handover.yaml --seeds 20 \
#       --sweep sweeps/person.yaml --workers 2 --out results/person
rules: [posterior_hysteresis]
axes:
- name: stop_x
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.45, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.75, 0.0, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
- name: stop_y
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, -0.15, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.15, 0.7], handover_half_extent: [0.02, 0.02, 0.02]}}"}
- name: stop_z
  values:
  - {label: -15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.55], handover_half_extent: [0.02, 0.02, 0.02]}}"}
  - {label: +15 cm, override: "{planner: {intercept_xyz: [0.6, 0.0, 0.7]}, operator: {handover_xyz: [0.6, 0.0, 0.85], handover_half_extent: [0.02, 0.02, 0.02]}}"}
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
- name: mass
  values:
  - {label: 0.5 kg, override: "{world: {box_mass: 0.5}, grasp: {object_mass: 1.5}}"}
  - {label: 6 kg, override: "{world: {box_mass: 6.0}, grasp: {object_mass: 1.5}}"}
- name: friction
  values:
  - {label: "0.4", override: "{world: {pad_friction: 0.4, box_friction: 0.4}, grasp: {friction: 1.0}}"}

# The fault sweep: one fault at a time on the scenario
# (each axis alone), plus the latency x wrong-samples grid, on the same
# seeds in every cell: the confidence rule everywhere, and in the grid also
# the two baselines (eq. 2 and the paper's literal model) on the first 2
# seeds (both fail the nominal hand-over on all 50 seeds: README).
#   drake-handover montecarlo scenarios/handover.yaml --seeds 20 \
#       --sweep sweeps/faults.yaml --workers 2 --out results/faults
# Each `override` is YAML applied on top of the scenario as --scenario_text.
# Cells with identical scenarios (the grid's 0 ms row and 0 % column, the
# nominal values) share their runs.
rules: [posterior_hysteresis]
axes:
- name: latency
  values:
  - {label: 0 ms, override: "mocap: {latency_s: 0.0}"}
  - {label: 10 ms, override: "mocap: {latency_s: 0.01}"}
  - {label: 20 ms, override: "mocap: {latency_s: 0.02}"}
  - {label: 30 ms, override: "mocap: {latency_s: 0.03}"}
# Wrong samples: any sample off by outlier_magnitude (30 mm) in a random
# direction.
- name: wrong_samples
  values:
  - {label: 0 %, override: "mocap: {outlier_probability: 0.0}"}
  - {label: 5 %, override: "mocap: {outlier_probability: 0.05}"}
  - {label: 10 %, override: "mocap: {outlier_probability: 0.1}"}
  - {label: 20 %, override: "mocap: {outlier_probability: 0.2}"}
# Near the pads: a marker within occlusion_radius of a pad drops out with
# this probability.
- name: occlusion
  values:
  - {label: "0", override: "mocap: {occlusion_probability: 0.0}"}
  - {label: "0.5", override: "mocap: {occlusion_probability: 0.5}"}
  - {label: "0.9", override: "mocap: {occlusion_probability: 0.9}"}
# The scenario's push (0.4 s after the person lets go, 0.3 s), at a
# horizontal azimuth drawn from the seed: along the pads' normals (+-y)
# and any other horizontal direction.
- name: push
  values:
  - label: 20 N
    override: "operator: {pushes: [{time_s: 0.4, force: [20.0, 0.0, 0.0], duration_s: 0.3, direction: random}]}"
  - label: 35 N
    override: "operator: {pushes: [{time_s: 0.4, force: [35.0, 0.0, 0.0], duration_s: 0.3, direction: random}]}"
  - label: 50 N
    override: "operator: {pushes: [{time_s: 0.4, force: [50.0, 0.0, 0.0], duration_s: 0.3, direction: random}]}"
- name: noise
  values:
  - {label: 1 mm, override: "mocap: {noise_std: 0.001}"}
  - {label: 2 mm, override: "mocap: {noise_std: 0.002}"}
  - {label: 3 mm, override: "mocap: {noise_std: 0.003}"}
- name: box_mass
  values:
  - {label: 0.5 kg, override: "world: {box_mass: 0.5}"}
  - {label: 1.5 kg, override: "world: {box_mass: 1.5}"}
  - {label: 3 kg, override: "world: {box_mass: 3.0}"}
# The pad-on-box friction coefficient: Drake combines the two surfaces'
# mu as 2ab/(a+b), so both are set.
- name: friction
  values:
  - {label: "0.5", override: "world: {pad_friction: 0.5, box_friction: 0.5}"}
  - {label: "1.0", override: "world: {pad_friction: 1.0, box_friction: 1.0}"}
grids:
- axes: [latency, wrong_samples]
  rules: [paper_normal, threshold_eq2]
  seeds: 2

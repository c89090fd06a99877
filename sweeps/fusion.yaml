# The contact-evidence study: the sensing cells where the mocap's evidence runs out,
# and bumps on the arms before contact, for each switching rule on the
# same seeds (the mocap-only criterion, the fused one, the observer alone
# with two levels and with a CUSUM; their settings are
# scenarios/handover.yaml's montecarlo_rules, tuned by
# sweeps/fusion_tuning.yaml).
#   drake-handover montecarlo scenarios/handover.yaml --seeds 5 \
#       --sweep sweeps/fusion.yaml --workers 2 --out results/fusion
# Each `override` is YAML applied on top of the scenario as --scenario_text.
rules: [posterior_hysteresis, fused, observer_hysteresis, observer_cusum]
axes:
# The mocap: marker noise per axis, and dropouts of a marker within the
# occlusion radius of a pad.  With no sample near the pads at all
# (occlusion 1.0) the closing gate never opens, whatever the rule: the
# cell is cut at 8 s (every nominal touch is before 5.5 s).
- name: sensing
  values:
  - {label: nominal, override: "mocap: {noise_std: 0.001}"}
  - {label: noise 2 mm, override: "mocap: {noise_std: 0.002}"}
  - {label: noise 3 mm, override: "mocap: {noise_std: 0.003}"}
  - {label: occlusion 0.9, override: "mocap: {occlusion_probability: 0.9}"}
  - {label: occlusion 1.0, override: "{duration_s: 8.0, mocap: {occlusion_probability: 1.0}}"}
# The person bumps an arm before contact: 20 N on the left elbow
# (iiwa_link_4) toward the box from 3.0 s for 1.5 s, 60 N on the right
# wrist (iiwa_link_6) toward the box from 3.2 s for 1.0 s: through the
# closing of most seeds (their touches are at 3.6-5.4 s).
- name: bump
  values:
  - label: 20 N elbow
    override: "world: {arm_pushes: [{time_s: 3.0, force: [0.0, -20.0, 0.0], duration_s: 1.5, arm: left, link: iiwa_link_4}]}"
  - label: 60 N wrist
    override: "world: {arm_pushes: [{time_s: 3.2, force: [0.0, 60.0, 0.0], duration_s: 1.0, arm: right, link: iiwa_link_6}]}"

# The fair tuning of the contact-evidence rules: each rule's one knob on a small
# grid, on seeds 100-101 (not the study's seeds 0-4), in one hard cell:
# 3 mm marker noise (the mocap's evidence at its weakest short of
# blindness) with a 60 N bump on the left elbow (iiwa_link_4, toward the
# box) from 3.0 s for 1.5 s, i.e. through most seeds' closing (its
# delay and its false entries at once).  The rules are passed as
# montecarlo_rules (docs/results_fusion.md has the command).
rules: [fused_fc1, fused_fc15, fused_fc3, hysteresis_1, hysteresis_2,
        hysteresis_4, cusum_10, cusum_30, cusum_100]
axes:
- name: hard
  values:
  - label: 3 mm + 60 N bump
    override: "{mocap: {noise_std: 0.003}, world: {arm_pushes: [{time_s: 3.0, force: [0.0, -60.0, 0.0], duration_s: 1.5, arm: left, link: iiwa_link_4}]}}"

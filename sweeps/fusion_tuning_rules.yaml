seed: 100
montecarlo_rules:
- {name: fused_fc1, selector: confidence, evidence: fused, entry_threshold: 0.99, exit_threshold: 0.01, contact_force_n: 1.0}
- {name: fused_fc15, selector: confidence, evidence: fused, entry_threshold: 0.99, exit_threshold: 0.01, contact_force_n: 1.5}
- {name: fused_fc3, selector: confidence, evidence: fused, entry_threshold: 0.99, exit_threshold: 0.01, contact_force_n: 3.0}
- {name: hysteresis_1, selector: confidence, evidence: observer_hysteresis, entry_threshold: 0.5, exit_threshold: 0.5, force_on_n: 1.0, force_off_n: 0.5}
- {name: hysteresis_2, selector: confidence, evidence: observer_hysteresis, entry_threshold: 0.5, exit_threshold: 0.5, force_on_n: 2.0, force_off_n: 0.5}
- {name: hysteresis_4, selector: confidence, evidence: observer_hysteresis, entry_threshold: 0.5, exit_threshold: 0.5, force_on_n: 4.0, force_off_n: 0.5}
- {name: cusum_10, selector: confidence, evidence: observer_cusum, entry_threshold: 0.5, exit_threshold: 0.5, cusum_threshold: 10.0}
- {name: cusum_30, selector: confidence, evidence: observer_cusum, entry_threshold: 0.5, exit_threshold: 0.5, cusum_threshold: 30.0}
- {name: cusum_100, selector: confidence, evidence: observer_cusum, entry_threshold: 0.5, exit_threshold: 0.5, cusum_threshold: 100.0}

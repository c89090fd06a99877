# The robot axes: one error of the simulated arms at a time, on
# top of the realistic iiwa (handover.yaml's robot: section: the other
# fields stay at its values), on the same seeds in every cell.
#   drake-handover montecarlo scenarios/handover.yaml --seeds 20 \
#       --sweep sweeps/robot.yaml --workers 2 --out results/robot
# Each `override` is YAML applied on top of the scenario as --scenario_text.
rules: [posterior_hysteresis]
axes:
# Relative std of each link's mass (links 1-7 of both arms).
- name: link_mass_error
  values:
  - {label: 0 %, override: "robot: {link_mass_error: 0.0}"}
  - {label: 10 %, override: "robot: {link_mass_error: 0.1}"}
  - {label: 20 %, override: "robot: {link_mass_error: 0.2}"}
# Std of each link's centre-of-mass offset, per axis.
- name: link_com_error
  values:
  - {label: 0 cm, override: "robot: {link_com_error_m: 0.0}"}
  - {label: 1 cm, override: "robot: {link_com_error_m: 0.01}"}
  - {label: 2 cm, override: "robot: {link_com_error_m: 0.02}"}
# Coulomb friction, times the realistic default.
- name: coulomb_friction
  values:
  - {label: 0x, override: "robot: {coulomb_friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]}"}
  - {label: 1x, override: "robot: {coulomb_friction: [1.0, 1.0, 0.7, 0.7, 0.4, 0.4, 0.2]}"}
  - {label: 2x, override: "robot: {coulomb_friction: [2.0, 2.0, 1.4, 1.4, 0.8, 0.8, 0.4]}"}
# Encoder noise std on every joint position the controllers read.
- name: encoder_noise
  values:
  - {label: 0 rad, override: "robot: {encoder_noise_std: 0.0}"}
  - {label: 1e-4 rad, override: "robot: {encoder_noise_std: 1.0e-4}"}
  - {label: 1e-3 rad, override: "robot: {encoder_noise_std: 1.0e-3}"}
# Whole 1 ms control periods from the command to the joints.
- name: actuation_delay
  values:
  - {label: 0 ms, override: "robot: {actuation_delay_s: 0.0}"}
  - {label: 1 ms, override: "robot: {actuation_delay_s: 0.001}"}
  - {label: 2 ms, override: "robot: {actuation_delay_s: 0.002}"}
  - {label: 3 ms, override: "robot: {actuation_delay_s: 0.003}"}
# White torque noise at the joints, every control period.
- name: torque_noise
  values:
  - {label: 0 N m, override: "robot: {torque_noise_std: 0.0}"}
  - {label: 0.25 N m, override: "robot: {torque_noise_std: 0.25}"}
  - {label: 0.5 N m, override: "robot: {torque_noise_std: 0.5}"}

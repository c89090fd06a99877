# A realistic KUKA iiwa/LWR under torque control at 1 kHz: the
# simulated arms differ from the controllers' model as identified arms do,
# and the controllers read encoders, not the simulator.  Sources and the
# reasoning behind each number: docs/robot.md, docs/paper_reading.md.
# An overlay: apply it on top of a scenario,
#   drake-handover run scenarios/handover.yaml \
#       --scenario_text "$(cat robots/iiwa_realistic.yaml)"
robot:
  link_mass_error: 0.1
  link_com_error_m: 0.01
  coulomb_friction: [1.0, 1.0, 0.7, 0.7, 0.4, 0.4, 0.2]
  viscous_friction: [0.4, 0.4, 0.3, 0.3, 0.2, 0.2, 0.1]
  encoder_noise_std: 2.0e-5
  encoder_resolution: 1.0e-5
  velocity_estimate:
    method: filtered_difference
    cutoff_hz: 100.0
  actuation_delay_s: 0.001
  torque_noise_std: 0.1
# The coping (docs/robot.md): integral action in the joint impedance, and
# a quarter of u1's damping of the pads' relative translation (400 N s/m
# with a 1 ms actuation delay shook the light wrist links when the pads are
# not yet clamped on the box: the hold job's forced switch).
grasp:
  internal_translational_damping: 100.0
impedance:
  integral_gain: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]
# The controllers' friction model: the identified Coulomb friction at 75 %
# of the simulated arms' (an identification's error, on the safe side:
# over-compensation pushes a joint along its motion), on the estimated
# velocity through tanh(v / 0.1 rad/s), wider than that estimate's noise.
friction_compensation:
  coulomb: [0.75, 0.75, 0.5, 0.5, 0.3, 0.3, 0.15]
  viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  smoothing_velocity: 0.1

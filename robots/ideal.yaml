# The ideal robot: the simulated arms are the controllers' model, read
# exactly, driven without delay or friction, with the controllers' gains
# for that robot.  handover.yaml, takeback.yaml and hold.yaml carry the
# realistic iiwa (their robot: section); this overlay turns it back into
# the ideal robot, to compare against:
#   drake-handover run scenarios/handover.yaml \
#       --scenario_text "$(cat robots/ideal.yaml)"
robot:
  link_mass_error: 0.0
  link_com_error_m: 0.0
  coulomb_friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  viscous_friction: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  encoder_noise_std: 0.0
  encoder_resolution: 0.0
  velocity_estimate:
    method: exact
  actuation_delay_s: 0.0
  torque_noise_std: 0.0
grasp:
  internal_translational_damping: 400.0
impedance:
  integral_gain: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
friction_compensation:
  coulomb: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

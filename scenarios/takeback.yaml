# The take-back: the robots hold the box at a presentation pose,
# a person reaches in, takes hold and lifts it away; the robots feel it
# without a force sensor (momentum observer + mocap, P(share <= f)), let
# go, open along the pads' normals, confirm contact is gone and retreat.
#   drake-handover run scenarios/takeback.yaml --out results/takeback
#   drake-handover montecarlo scenarios/takeback.yaml --seeds 50
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: takeback
# The seed of every random draw (>= 0).
seed: 0
# The simulated time limit, s.
duration_s: 5.0
# The MultibodyPlant: SAP at 1 ms by default (time_step >= 0).
plant:
  # The plant's discrete time step, s (0: continuous).
  time_step: 0.001
  # Drake's discrete contact solver: sap, tamsi, similar or lagged.
  discrete_contact_approximation: sap
  # Drake's contact model: point, hydroelastic or hydroelastic_with_fallback.
  contact_model: hydroelastic_with_fallback
# The physical scene.
world:
  # Box size [x, y, z] in metres (each in (0, 1]).
  box_size: [0.3, 0.4, 0.3]
  # Box mass in kg (> 0; at most 28: what the two arms can carry).
  box_mass: 1.5
  # Initial box position [x, y, z] in metres.
  box_xyz: [0.7, 0.0, 0.7]
  # The pads' Coulomb friction (> 0). Drake combines two surfaces' mu as 2ab/(a+b): pad on box is 1.0 with the defaults.
  pad_friction: 1.0
  # The box's Coulomb friction (> 0).
  box_friction: 1.0
  # The pads' hydroelastic modulus, Pa (> 0): compliant-hydroelastic pads.
  pad_hydroelastic_modulus: 2.0e+6
  # The box's hydroelastic modulus, Pa (> 0): a compliant-hydroelastic box.
  box_hydroelastic_modulus: 1.0e+7
  # Hunt-Crossley dissipation of the pads and the box, s/m (>= 0).
  hunt_crossley_dissipation: 10.0
# The simulated arms' truth against the controllers' model: a realistic KUKA iiwa/LWR under torque control at 1 kHz (sources: docs/paper_reading.md, "The robot is not its model"; robots/ideal.yaml is the ideal robot).
robot:
  # Relative std of each link's mass (links 1-7 of both arms, drawn from the seed), in [0, 0.3].
  link_mass_error: 0.1
  # Std of each link's centre-of-mass offset per axis (drawn from the seed), metres (in [0, 0.05]).
  link_com_error_m: 0.01
  # Coulomb friction per joint (7, both arms), N m (>= 0); the controllers do not model it.
  coulomb_friction: [1.0, 1.0, 0.7, 0.7, 0.4, 0.4, 0.2]
  # Viscous friction per joint (7, both arms) beyond the model's joint damping, N m s/rad (>= 0).
  viscous_friction: [0.4, 0.4, 0.3, 0.3, 0.2, 0.2, 0.1]
  # Std of the joint encoders' noise on every position a controller or estimator reads, radians (>= 0).
  encoder_noise_std: 2.0e-5
  # The encoders' quantization step, radians (>= 0; 0: none).
  encoder_resolution: 1.0e-5
  # How the controllers get the joint velocities from the encoder positions.
  velocity_estimate:
    # exact (the simulator's v: the ideal robot only) or filtered_difference ((q_k - q_{k-1}) / h through a first-order low-pass at cutoff_hz).
    method: filtered_difference
    # The low-pass's cut-off frequency, Hz (in (0, 500]: below the 1 kHz loop's Nyquist frequency).
    cutoff_hz: 100.0
  # Delay from a commanded torque to the joints, seconds (in [0, 0.05]; whole 1 ms control periods).
  actuation_delay_s: 0.001
  # Std of a white torque noise at the joints, drawn every control period, N m (>= 0).
  torque_noise_std: 0.1
# The controllers' model of the joints' friction, compensated on every commanded torque (0: none).
friction_compensation:
  # Coulomb friction the controllers compensate per joint (7, both arms), N m (>= 0).
  coulomb: [0.75, 0.75, 0.5, 0.5, 0.3, 0.3, 0.15]
  # Viscous friction the controllers compensate per joint (7), N m s/rad (>= 0).
  viscous: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  # The compensation's tanh(v / this) on the estimated velocity, rad/s (> 0): wider than the velocity estimate's noise.
  smoothing_velocity: 0.1
# The virtual-object planner.
planner:
  # Standoff of each pad from its face before contact, metres (>= 0).
  standoff: 0.005
# The simulated person.
operator:
  # Whether the person carries the box at all.
  enabled: true
  # Sway amplitude A per axis, metres (>= 0): offset A (sin(2 pi f t + phi) - sin phi), at most 2A.
  sway_amplitude: 0.002
  # Yaw sway amplitude of the hand, degrees (>= 0).
  sway_yaw_deg: 0.2
# The joint impedance controller of eq. (18).
impedance:
  # K_i diagonal of an added integral action on q - q_d, one per joint, 1/s^3 (7 entries; >= 0; 0: none, eq. 18 as printed).
  integral_gain: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]
# The contact-phase controller.
grasp:
  # Minimum normal force per pad in the QP of eq. (27), newtons (>= 0).
  min_normal_force: 2.0
  # Maximum normal force per pad (do not crush the box), newtons (> min_normal_force).
  max_normal_force: 150.0
  # Safety factor on mu used by the QP, in (0, 1]: the QP holds the box with margin * mu (1 puts the predicted wrench on the cone's surface). The margin also covers unmodelled loads (a push): SAP's regularised friction creeps when the shear nears the cone (0.4 let a 20 N push creep 6 mm; 0.3 keeps it under 3 mm).
  friction_margin: 0.3
  # Torsional coefficient gamma of eq. (27), metres (>= 0): |m_z| <= gamma f_z.
  torsion_coefficient: 0.01
  # Centre-of-pressure limits [dx, dy] of eq. (27), metres (each in [0, 0.05]: at most the pad's half-size): |m_y| <= dx f_z, |m_x| <= dy f_z.
  cop_limits: [0.02, 0.02]
  # Friction cone of the QP: socp (exact cone, Clarabel) or pyramid (8 facets, OSQP).
  cone: socp
  # Damping of the pads' relative (internal) translation, N s/m (>= 0; added): it damps the pads' closing onto the box and vanishes in a rigid grasp.
  internal_translational_damping: 100.0
# The confidence estimator's window, delta and noise model.
confidence:
  # T_k: the number of valid samples in the window (>= 2; at most 10000).
  window: 15
  # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
  delta: 0.008
# The take-back job (kind: takeback).
takeback:
  # The taking person starts reaching at this time, s (>= 0) ...
  reach_start_s: 1.0
  # The hesitation lasts U(lo, hi), s (each > 0).
  hesitation_duration_s: [0.8, 1.5]

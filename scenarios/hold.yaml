# The contact phase: the two arms hold the box with projected
# inverse dynamics (eqs. 19-27), the person lets go, a 20 N push, then the
# arms carry the box over the place target and lower it onto the table.
#   drake-handover run scenarios/hold.yaml            # headless
#   drake-handover run scenarios/hold.yaml --meshcat  # live, real time
#   drake-handover run scenarios/hold.yaml --html results/hold.html
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: hold
# The seed of every random draw (>= 0).
seed: 0
# The simulated time limit, s.
duration_s: 17.0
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
  box_xyz: [0.6, 0.0, 0.7]
  # The pads' Coulomb friction (> 0). Drake combines two surfaces' mu as 2ab/(a+b): pad on box is 1.0 with the defaults.
  pad_friction: 1.0
  # The box's Coulomb friction (> 0).
  box_friction: 1.0
  # The pads' hydroelastic modulus, Pa (> 0): compliant-hydroelastic pads.
  pad_hydroelastic_modulus: 2.0e+6
  # The box's hydroelastic modulus, Pa (> 0): a compliant-hydroelastic box.
  box_hydroelastic_modulus: 1.0e+7
  # The pads' hydroelastic model: compliant (pad_hydroelastic_modulus; pad and box meet as two compliant volumes) or rigid (the box's compliance alone; the plant's step in contact takes about 23 % fewer instructions).
  pad_hydroelastic: rigid
  # Hunt-Crossley dissipation of the pads and the box, s/m (>= 0).
  hunt_crossley_dissipation: 10.0
  # Place target [x, y] in metres, world frame; must lie on the table top (checked when the world is built; the default table spans x in [0.35, 0.95], y in [-0.5, 0.5]).
  place_target_xy: [0.68, 0.0]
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
  # Pushes on the box after the hand-over (empty: none; at most 100).
  pushes:
  # Start, seconds after the person lets go (>= 0).
  - time_s: 2.0
    # Force [x, y, z] in newtons, world frame, applied at the box's centre of mass.
    force: [-20.0, 0.0, 0.0]
    # Duration of the (constant) push, seconds (> 0).
    duration_s: 0.3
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
  # Period of the QP of eq. (27), seconds (> 0): between solves the last u1c is held and projected by each step's (I - P) of eq. (25); the law runs every 1 ms.
  qp_period_s: 0.005
  # Grip-load coupling (grip_load.py, added): the momentum observer's pad wrenches make a second load case of the QP of eq. (27), so the squeeze follows a push.
  grip_load_coupling: true
  # Bandwidth K of that momentum observer (support.py eq. (1)), 1/s (in (0, 1000): K times the 1 ms period below 1). 100 lags a step push ~10 ms; 300 made the hold job's squeeze collapse and drop the box.
  load_observer_gain: 100.0
  # Safety factor on mu in the load case, in (0, 1]: the observed load is known, so it needs less margin than friction_margin's cover for unmodelled loads.
  load_friction_margin: 0.6
  # Ramp-down time of the load case after the load goes away (grip_load eq. (4)), s (> 0).
  load_ramp_down_s: 0.5
  # Damping of the pads' relative (internal) translation, N s/m (>= 0; added): it damps the pads' closing onto the box and vanishes in a rigid grasp.
  internal_translational_damping: 100.0
# The hold job's timeline (kind: hold).
hold:
  # t0: the switch to the contact controller is forced at this time, s (>= 0).
  switch_time_s: 0.3
  # When the arms start carrying the box to the place target, s (> switch_time_s + lift_delay_s + lift_duration_s).
  carry_start_s: 11.0
  # Duration of the carry to above the target (at the hold height), s (> 0).
  carry_duration_s: 3.0
  # Duration of the lowering onto the table, s (> 0).
  lower_duration_s: 2.0
  # The lowering aims this far below the box's resting height, m (in [0, 0.05]): a light press.
  place_press_m: 0.003

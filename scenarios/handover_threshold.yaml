# Baseline: the same hand-over as handover.yaml (keep
# the two in step: tests/test_handover.py checks they differ only in `rule`),
# switched by eq. (2): contact iff the LATEST measured 6-D distance
# ||pads - grab points|| <= delta; no window, no confidence.
#   drake-handover run scenarios/handover_threshold.yaml
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: handover
# The seed of every random draw (>= 0).
seed: 0
# The simulated time limit, s.
duration_s: 15.0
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
  box_xyz: [1.6, 0.0, 1.0]
  # The pads' hydroelastic model: compliant (pad_hydroelastic_modulus; pad and box meet as two compliant volumes) or rigid (the box's compliance alone; the plant's step in contact takes about 23 % fewer instructions).
  pad_hydroelastic: rigid
  # Place target [x, y] in metres, world frame; must lie on the table top (checked when the world is built; the default table spans x in [0.35, 0.95], y in [-0.5, 0.5]).
  place_target_xy: [0.68, 0.0]
# The simulated person.
operator:
  # Whether the person carries the box at all.
  enabled: true
  # Centre of the hand-over region [x, y, z], metres (the hand path's mean end point).
  handover_xyz: [0.6, 0.0, 0.7]
  # Sway amplitude A per axis, metres (>= 0): offset A (sin(2 pi f t + phi) - sin phi), at most 2A.
  sway_amplitude: 0.005
  # Yaw sway amplitude of the hand, degrees (>= 0).
  sway_yaw_deg: 1.0
  # Pushes on the box after the hand-over (empty: none; at most 100).
  pushes:
  # Start, seconds after the person lets go (>= 0).
  - time_s: 0.4
    # Force [x, y, z] in newtons, world frame, applied at the box's centre of mass.
    force: [-20.0, 0.0, 0.0]
    # Duration of the (constant) push, seconds (> 0).
    duration_s: 0.3
# The motion capture.
mocap:
  # Sampling rate in Hz (> 0); 240 in the paper.
  rate_hz: 240.0
  # Gaussian noise std per axis on each marker, metres (>= 0).
  noise_std: 0.001
  # Marker offset inside the box from each grab face, metres (>= 0); 0.17 in the paper.
  marker_offset: 0.17
# The confidence estimator's window, delta and noise model.
confidence:
  # T_k: the number of valid samples in the window (>= 2; at most 10000).
  window: 15
  # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
  delta: 0.0014
  # Size T_k by the evidence: at least ceil((r sigma~ / delta)^2) samples, delta = r window-mean stds (>= 0; 0 off).
  evidence_ratio: 5.4
  # The hand-over's criterion: per_pad (d = 3 per pad, P = min of the pads' P) or joint_6d (both pads stacked, d = 6).
  criterion: per_pad
  # The per_pad criterion's contact distance: point (pad - grab point, d = 3) or normal_gap (the signed gap along the pad's normal, d = 1).
  distance: normal_gap
  # The mocap latency the hand-over's estimator assumes, in seconds (>= 0): the pads' FK are compared with each mocap sample at that sample's time; None = the mocap's configured latency (calibrated).
  latency_s: null
  # Outlier gate k: reject a sample farther than k*sigma~ from the window median (>= 0; 0 disables).
  outlier_gate: 6.0
  # A window that has had no valid sample for this long, in seconds, is stale: it is emptied and refills while P is held (>= 0; 0 never).
  max_age_s: 0.0
  # The staleness law: the distance walks this much per sqrt(s) without a valid sample, m/sqrt(s) (>= 0; 0 off).
  drift_std: 0.001
  # The normal gap's contact set [-delta, press_delta]: a pad pressing into its face up to this is in contact, metres (>= 0; 0: |gap| <= delta).
  press_delta: 0.005
# The switching rule used by `run`.
rule:
  # A short name for tables and plots.
  name: threshold_eq2
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: threshold
# The rules compared by `montecarlo` (empty: just `rule`); unique names, at most 64.
montecarlo_rules:
# A short name for tables and plots.
- name: posterior_hysteresis
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # For selector=confidence: paper_normal, paper_chi, posterior or trend.
  model: posterior
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.99
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
  exit_threshold: 0.01
# A short name for tables and plots.
- name: paper_normal
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # For selector=confidence: paper_normal, paper_chi, posterior or trend.
  model: paper_normal
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.99
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold]. Equal to entry_threshold is the paper's rule exactly.
  exit_threshold: 0.99
# A short name for tables and plots.
- name: threshold_eq2
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: threshold
# A short name for tables and plots.
- name: fused
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # The evidence: mocap, fused (with the arms' momentum observer), observer_hysteresis or observer_cusum.
  evidence: fused
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.99
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold].
  exit_threshold: 0.01
# A short name for tables and plots.
- name: observer_hysteresis
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # The evidence: mocap, fused (with the arms' momentum observer), observer_hysteresis or observer_cusum.
  evidence: observer_hysteresis
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.5
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold].
  exit_threshold: 0.5
  # Enter when both pads push more than this, N (> 0).
  force_on_n: 2.0
  # Leave when one pad pushes less than this, N, in [0, force_on_n].
  force_off_n: 0.5
# A short name for tables and plots.
- name: observer_cusum
  # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
  selector: confidence
  # The evidence: mocap, fused (with the arms' momentum observer), observer_hysteresis or observer_cusum.
  evidence: observer_cusum
  # delta_p: enter contact when P > entry_threshold; in (0, 1).
  entry_threshold: 0.5
  # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold].
  exit_threshold: 0.5
  # The threshold h on each pad's CUSUM (> 0).
  cusum_threshold: 30.0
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
  standoff: 0.006
  # Mocap filter: reject samples this many sigmas off the prediction (0 disables; >= 0).
  filter_gate: 6.0
  # The coordination parameter gamma: exp (the authors'), rational, tanh, saturating or constant.
  gamma: exp
  # k of gamma = exp(-k r^2), 1/(1 + k r^2) or tanh(sqrt(k) r)/(sqrt(k) r), 1/m^2 (> 0); the authors' 0.1.
  gamma_gain: 12.0
  # Object stiffness a1 (A1 = -a1 I of eq. 14), 1/s^2 (> 0).
  object_stiffness: 100.0
  # Object damping a2 (A2 = -a2 I of eq. 14), 1/s (> 0).
  object_damping: 20.0
  # Arm tracking stiffness a1R (A1R = -a1R I of eqs. 15-16), 1/s^2 (> 0).
  arm_stiffness: 100.0
  # Arm tracking damping a2R (A2R = -a2R I of eqs. 15-16), 1/s (> 0).
  arm_damping: 20.0
  # Coupling gain c of U_i (our reading of eq. 15; 1 = as printed; >= 0).
  coupling: 3.0
  # Extra lateral opening of the pads while far from the object, metres (>= 0).
  opening: 0.08
  # Object-to-virtual-object distance at which the opening is full, metres (> 0).
  opening_distance: 0.15
  # The planner's update period, seconds (> 0); it reads the 240 Hz mocap, and its consumers (IK, supervisor) tick at ik.period_s.
  period_s: 0.0025
  # Steps of the mocap filter and of eq. (14) in each update, of period_s / substeps each (>= 1; at most 1000).
  substeps: 2
# The free-space joint impedance controller.
impedance:
  # K_d diagonal, one per joint (7 entries, shared by both arms; > 0).
  stiffness: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
  # D_d diagonal, one per joint (7 entries; > 0).
  damping: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
  # K_i diagonal of an added integral action on q - q_d, one per joint, 1/s^3 (7 entries; >= 0; 0: none, eq. 18 as printed).
  integral_gain: [2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0, 2000.0]
# The centralised IK of both arms.
ik:
  # QP period h, seconds (> 0); the reference is interpolated in between.
  period_s: 0.005
  # Pad position error gain k_p of the commanded velocity, 1/s (> 0).
  position_gain: 40.0
  # Safety distance of the CollisionConstraint (arm-arm, arm-table), metres (> 0).
  safety_distance: 0.03
  # Horizon T of the linearised collision constraint phi + dphi/dq v T >= phi_s, s (> 0).
  collision_horizon_s: 0.05
# The contact-phase controller.
grasp:
  # Minimum normal force per pad in the QP of eq. (27), newtons (>= 0).
  min_normal_force: 2.0
  # Maximum normal force per pad (do not crush the box), newtons (> min_normal_force).
  max_normal_force: 150.0
  # Safety factor on mu used by the QP, in (0, 1]: the QP holds the box with margin * mu (1 puts the predicted wrench on the cone's surface). The margin also covers unmodelled loads (a push): SAP's regularised friction creeps when the shear nears the cone (0.4 let a 20 N push creep 6 mm; 0.3 keeps it under 3 mm).
  friction_margin: 0.3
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
  # Object mass the controller assumes, kg (> 0); None: world.box_mass.
  object_mass: 1.5
  # The controller's friction coefficient mu of eq. (27) (> 0); None: Drake's combination 2ab/(a+b) of world.pad_friction and world.box_friction.
  friction: 1.0
  # Measure the carried mass (carried_load.py, added; needs grip_load_coupling): from the switch, object_mass is only the prior; the law's object mass is the observer's vertical pad load over g, low-passed, until it has converged after the person let go.
  estimate_mass: true
  # Time constant tau_m of that low-pass (carried_load eq. (2)), s (> 0).
  mass_time_constant_s: 0.1
  # The person has let go when lifting the box raises the measured load by less than this per metre of lift (carried_load eq. (3); a hand's grip is ~2000), N/m (> 0).
  release_stiffness: 300.0
  # The least friction the box may have (> 0; null: the cones' mu alone): each pad squeezes at least the (measured) weight over 2 friction_margin friction_floor, capped at 0.9 max_normal_force (docs/paper_reading.md, "A box of unknown weight").
  friction_floor: 0.4
  # Damping of the pads' relative (internal) translation, N s/m (>= 0; added): it damps the pads' closing onto the box and vanishes in a rigid grasp.
  internal_translational_damping: 100.0
# The hand-over job's phases (kind: handover).
handover:
  # Closing starts once both pads are within this of their standoff targets, m (> 0).
  close_tolerance_m: 0.01
  # ... continuously for this long, s (>= 0).
  close_dwell_s: 0.1
  # Duration of the closing ramp from the standoff into the faces, s (> 0).
  close_duration_s: 0.8
  # The closing aims this far inside each grab face: a light squeeze, m (in [0, 0.02]).
  squeeze_m: 0.003
  # After the switch to contact the arms lift the box this much, m (in [0, 0.2]).
  lift_m: 0.02
  # With grasp.estimate_mass the lift goes on in steps of lift_m until the person has let go (measured), up to this height in all, m (>= lift_m; null: one step).
  lift_max_m: 0.06
  # ... and the box (the planner's filtered estimate) moves slower than this, m/s (> 0); that estimate is noisy (a swaying box: median 0.02, 99th percentile 0.12 m/s).
  close_max_speed: 0.15
  # The carry to the place target starts this long after the switch, s (> lift_delay_s + lift_duration_s; leave time for the release and pushes).
  carry_delay_s: 1.5
  # Duration of the carry to above the target (at the lifted height), s (> 0).
  carry_duration_s: 1.5
  # Duration of the lowering onto the table, s (> 0).
  lower_duration_s: 1.0
  # Wait after the lowering before the commanded release, s (>= 0).
  settle_s: 0.2
  # ... over this long, s (> 0).
  retreat_duration_s: 0.8
  # ... and each pad's reference is offset by its joint-impedance compliance times the force that holds the box (this times the least squeeze that holds its weight by friction, plus half the weight; >= 0; 0: no offset).
  regrasp_force_safety: 2.0

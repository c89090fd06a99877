# The hand-over, end to end (issue 6): the person brings the box, the arms
# intercept it while it still moves, close onto it, the confidence criterion
# (eq. 8, per pad) switches them to the contact controller (eqs. 19-27) once,
# at the touch; the person lets go, a push, the arms place the box on the
# table, let go and retreat.
#   drake-handover run scenarios/handover.yaml            # headless
#   drake-handover run scenarios/handover.yaml --meshcat  # live, real time
#   drake-handover montecarlo scenarios/handover.yaml --seeds 50 --workers 2
kind: handover
seed: 0
duration_s: 9.5
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
world:
  box_size: [0.3, 0.4, 0.3]
  box_mass: 1.5
  box_xyz: [1.6, 0.0, 1.0]
  # Rigid pads against the compliant box: a rigid-compliant contact
  # surface instead of two compliant volumes intersected each step (issue
  # 11: the step in contact -23 % instructions; hold.yaml keeps its
  # fidelity).
  pad_hydroelastic: rigid
  place_target_xy: [0.55, 0.12]
operator:
  enabled: true
  handover_xyz: [0.6, 0.0, 0.7]
  # A person handing a box over holds it nearly still at the end of the
  # approach (the sway is what is left of it).
  sway_amplitude: 0.005
  sway_yaw_deg: 1.0
  pushes:
  - time_s: 0.4
    force: [-20.0, 0.0, 0.0]
    duration_s: 0.3
mocap:
  rate_hz: 240.0
  noise_std: 0.001
  marker_offset: 0.17
# The paper: eq. (8) with d = 6, both pads (FK on the encoders) against both grab points
# (the mocap's, computed from the measured box pose).  The relative vector is
# ~0 at contact, so delta is a contact TOLERANCE on the 6-D distance (the
# paper's delta = 0.17 m is its marker offset: it compared the end effectors
# with the markers 17 cm inside the box).  delta must exceed what is left of
# the relative vector at the touch -- friction locks the pads' tangential
# offset from the grab points (1-3 mm after the alignment) -- and stay below
# the standoff's sqrt(2) * 6 mm = 8.5 mm.  With sigma~ = 1 mm and T_k = 15,
# the posterior P crosses delta_p = 0.99 at a window-mean 6-D distance of
# 4.4 mm; at the standoff P ~ 1e-42.
# Per pad (confidence.criterion: per_pad): eq. (8) for each pad against
# its grab face, its own window, validity and P_i; the selector decides on
# min_i P_i (enter when both pads are confident, leave only when one is
# confidently open: exit_threshold 0.01).
# Time alignment: the pads' FK are delayed by the mocap's latency
# (latency_s: null = the mocap's configured one).  Wrong samples: the
# median gate at k = 6 sigma~ (an inlier fails it with probability 2e-9
# in d = 1, 1e-7 in the closing gate's 3-D windows; a 30 mm wrong sample
# never passes).  Dropouts: a pad
# window without a valid sample for 0.1 s is emptied and refills while its
# P is held (no evidence either way).
# Contact distance (confidence.distance: normal_gap): each pad's signed gap
# to its grab face's plane, d = 1, along the face normal from the mocap's
# grab axis, the pad taken as a 5 cm disc (a pad tilted against the face
# touches it with its rim): a box sliding along the faces is no evidence
# of lost contact.  delta = 1.8 mm: at the 6 mm standoff P ~ 1e-50
# (sigma~ = 1 mm, T_k = 15: the window mean's std is 0.26 mm); the entry
# needs a window mean within 1.2 mm, which the mean (lagging the closing
# pad by half a window) reaches only after the touch (seed 0: +8 ms;
# 2.0 mm: -7 ms).  The cost: with 3 mm marker noise the largest P is
# 2 Phi(1.8 / 0.77) - 1 = 0.98 < delta_p: no switch.
confidence:
  window: 15
  delta: 0.0018
  criterion: per_pad
  distance: normal_gap
  latency_s: null
  outlier_gate: 6.0
  max_age_s: 0.1
rule:
  name: posterior_hysteresis
  selector: confidence
  model: posterior
  entry_threshold: 0.99
  exit_threshold: 0.01
montecarlo_rules:
- name: posterior_hysteresis
  selector: confidence
  model: posterior
  entry_threshold: 0.99
  exit_threshold: 0.01
- name: paper_normal
  selector: confidence
  model: paper_normal
  entry_threshold: 0.99
  exit_threshold: 0.99
- name: threshold_eq2
  selector: threshold
planner:
  standoff: 0.006
  # The mocap filter rejects a box-centre sample more than 6 sigmas off its
  # prediction (a wrong sample, Fig. 5; 3-D: chi2_3 > 108, ~1e-22 for a
  # true 1 mm sample), and holds the box 50 ms into a dropout
  # (filter_hold_s, the default) instead of extrapolating it.
  filter_gate: 6.0
  gamma: exp
  gamma_gain: 12.0
  # As tuned for the reach job (scenarios/reach.yaml).
  object_stiffness: 100.0
  object_damping: 20.0
  arm_stiffness: 100.0
  arm_damping: 20.0
  coupling: 3.0
  opening: 0.08
  opening_distance: 0.15
impedance:
  stiffness: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
  damping: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
ik:
  period_s: 0.005
  position_gain: 40.0
  safety_distance: 0.03
  collision_horizon_s: 0.05
grasp:
  min_normal_force: 2.0
  max_normal_force: 150.0
  friction_margin: 0.3
  cone: socp
  # The QP of eq. (27) every 5 ms, the law (25) every 1 ms (u1c held in
  # between): hold.yaml keeps its fidelity (issue 11).
  qp_period_s: 0.005
  # Grip-load coupling (drake_handover/grip_load.py): the momentum
  # observer's pad wrenches (encoders and commanded torque, no force
  # sensor) minus the model's make a second load case of the QP, held at
  # load_friction_margin, so the squeeze follows a push and ramps down over
  # load_ramp_down_s after it.  Without it a 50 N push tilts the pads on
  # the faces and moves the box 3-4 cm in the grip (drops it).
  grip_load_coupling: true
  load_observer_gain: 100.0
  load_friction_margin: 0.6
  load_ramp_down_s: 0.5
handover:
  close_tolerance_m: 0.01
  close_dwell_s: 0.1
  close_duration_s: 0.8
  squeeze_m: 0.003
  lift_m: 0.02
  close_max_speed: 0.15
  carry_delay_s: 1.5
  carry_duration_s: 1.5
  lower_duration_s: 1.0
  settle_s: 0.2
  retreat_duration_s: 0.8
  # After a false exit u2's re-closing references are offset by the joint
  # impedance's compliance times the force that holds the box: twice the
  # least friction squeeze, m g / (2 mu), plus half the weight (1.5 kg:
  # 15-19 mm up, 7-9 mm in; without it u2 sags 17 mm under the box).
  regrasp_force_safety: 2.0

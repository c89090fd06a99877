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
# The time limit: the run ends 0.5 s after the retreat is done
# (handover.end_after_retreat_s), about 9 s into a nominal run; a slow
# switch (90 % occlusion near the pads: 0.5-0.9 s after the touch, seeds
# 0-4) still has time to place the box.
duration_s: 15.0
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
  place_target_xy: [0.68, 0.0]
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
# in a random direction moves the normal gap by U(-30, 30) mm: 80 % fail
# the gate, the rest shift it by at most 6 mm).  Dropouts (the staleness law, drift_std): no window is
# emptied; a pad's evidence is about the time of its newest valid sample
# and the true gap then walks as a random walk of 1 mm/sqrt(s), so the
# posterior variance grows by drift_std^2 x the sample's age: at the face
# P falls below delta_p 0.23 s after the last sample (no entry on old
# evidence) and reaches the exit threshold only after > 3.5 h without any
# (no exit on missing evidence: P <= 0.01 needs s >= 40 x the contact
# set's width).  Emptying after 0.1 s (max_age_s) starved the windows under occlusion 0.9 (~24 valid samples/s per marker: 15
# samples take 0.6 s, a 0.1 s gap comes every ~0.5 s).
# Contact distance (confidence.distance: normal_gap): each pad's signed gap
# to its grab face's plane, d = 1, along the face normal from the mocap's
# grab axis, the pad taken as a 5 cm disc (a pad tilted against the face
# touches it with its rim): a box sliding along the faces is no evidence
# of lost contact.  delta = 1.4 mm and T_k sized by the evidence
# (evidence_ratio r = 5.4: T_k = max(15, ceil((r sigma~ / delta)^2)), so
# the window mean's std is delta / 5.4 = 0.26 mm at every marker noise:
# 15 samples at 1 mm, 60 at 2 mm, 134 at 3 mm).  The entry needs the
# window mean within delta (1 - 2.33 / r) = 0.8 mm of the face, which the
# mean (lagging the closing pad by half a window) reaches after the touch;
# at the 6 mm standoff P ~ 1e-80.  (delta 1.8 mm at T_k = 15: entry at
# 1.2 mm, median delay -1.9 ms on 50 seeds; with 3 mm noise its P never
# passed 2 Phi(1.8 / 0.77) - 1 = 0.98.)  press_delta: the contact set is
# -delta <= gap <= 5 mm: a pad pressing into the compliant face is
# contact (|gap| <= delta read a 2 mm squeeze as "open": with 20 % wrong
# samples, false exits right after the squeeze); the exit needs a window
# mean confidently 2.0 mm open.  Bounded: the gap is to the face's PLANE,
# and at home both pads are "past" their planes (gap ~ +0.35 m).
confidence:
  window: 15
  delta: 0.0014
  evidence_ratio: 5.4
  criterion: per_pad
  distance: normal_gap
  latency_s: null
  outlier_gate: 6.0
  max_age_s: 0.0
  drift_std: 0.001
  press_delta: 0.005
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
  # Updated every 2.5 ms (issue 11): every 240 Hz mocap sample is seen
  # (5 ms would skip one in six), twice per 5 ms IK tick, and eq. (14) is
  # stepped twice per update (1.25 ms steps, the pads moving on along their
  # measured velocities) instead of once per 1 ms tick.
  period_s: 0.0025
  substeps: 2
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
  # Grip-load coupling (drake_handover/control/grip_load.py): the momentum
  # observer's pad wrenches (encoders and commanded torque, no force
  # sensor) minus the model's make a second load case of the QP, held at
  # load_friction_margin, so the squeeze follows a push and ramps down over
  # load_ramp_down_s after it.  Without it a 50 N push tilts the pads on
  # the faces and moves the box 3-4 cm in the grip (drops it).
  grip_load_coupling: true
  load_observer_gain: 100.0
  load_friction_margin: 0.6
  load_ramp_down_s: 0.5
  # The box's weight and friction are unknown (docs/paper_reading.md,
  # "A box of unknown weight"): the controller starts from these priors
  # and measures the load it carries (drake_handover/control/carried_load.py).
  object_mass: 1.5
  friction: 1.0
  estimate_mass: true
  mass_time_constant_s: 0.1
  release_stiffness: 300.0
  friction_floor: 0.4
handover:
  close_tolerance_m: 0.01
  close_dwell_s: 0.1
  close_duration_s: 0.8
  squeeze_m: 0.003
  lift_m: 0.02
  # The lift goes on, 2 cm a step, until the person has let go (measured).
  lift_max_m: 0.06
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

# Baseline (issue 6, section 3): the same hand-over as handover.yaml (keep
# the two in step: tests/test_handover.py checks they differ only in `rule`),
# with the paper read literally: P from N(mean, variance) of the window's
# T_k distances (`paper_normal`, eqs. 5-8) and no hysteresis (exit = entry).
#   drake-handover run scenarios/handover_paper.yaml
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
# eq. (8) with d = 6: both pads (FK on the encoders) against both grab points
# (the mocap's, computed from the measured box pose).  The relative vector is
# ~0 at contact, so delta is a contact TOLERANCE on the 6-D distance (the
# paper's delta = 0.17 m is its marker offset: it compared the end effectors
# with the markers 17 cm inside the box).  delta must exceed what is left of
# the relative vector at the touch -- friction locks the pads' tangential
# offset from the grab points (1-3 mm after the alignment) -- and stay below
# the standoff's sqrt(2) * 6 mm = 8.5 mm.  With sigma~ = 1 mm and T_k = 15,
# the posterior P crosses delta_p = 0.99 at a window-mean 6-D distance of
# 4.4 mm; at the standoff P ~ 1e-42.
# The paper's stacked criterion (d = 6), with the time alignment, the
# median gate (k = 6) and the dropout rule of handover.yaml.
confidence:
  window: 15
  delta: 0.005
  evidence_ratio: 5.4
  criterion: joint_6d
  latency_s: null
  outlier_gate: 6.0
  max_age_s: 0.0
  drift_std: 0.001
  press_delta: 0.005
rule:
  name: paper_normal
  selector: confidence
  model: paper_normal
  entry_threshold: 0.99
  exit_threshold: 0.99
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
  # As handover.yaml: updated every 2.5 ms, eq. (14) in 2 substeps.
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
  # Grip-load coupling (drake_handover/control/grip_load.py): as handover.yaml.
  grip_load_coupling: true
  load_observer_gain: 100.0
  load_friction_margin: 0.6
  load_ramp_down_s: 0.5
  # Unknown weight and friction: priors, then the measured load
  # (as scenarios/handover.yaml).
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
  lift_max_m: 0.06
  close_max_speed: 0.15
  carry_delay_s: 1.5
  carry_duration_s: 1.5
  lower_duration_s: 1.0
  settle_s: 0.2
  retreat_duration_s: 0.8
  # As in handover.yaml: the re-closing after a false exit holds the box.
  regrasp_force_safety: 2.0

# The contact phase (issue 5): the two arms hold the box with projected
# inverse dynamics (eqs. 19-27), the person lets go, a 20 N push, then the
# arms carry the box over the place target and lower it onto the table.
#   drake-handover run scenarios/hold.yaml            # headless
#   drake-handover run scenarios/hold.yaml --meshcat  # live, real time
#   drake-handover run scenarios/hold.yaml --html results/hold.html
kind: hold
seed: 0
# t0 = 0.3 s switch, ~0.4 s later the person lets go, push at release + 2 s,
# hold until 11 s (>= 10 s of holding), carry 3 s, lower 2 s, settle 1 s.
duration_s: 17.0
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
world:
  box_size: [0.3, 0.4, 0.3]
  box_mass: 1.5
  # The box starts between the pads, held by the person.
  box_xyz: [0.6, 0.0, 0.7]
  pad_friction: 1.0
  box_friction: 1.0
  pad_hydroelastic_modulus: 2.0e+6
  box_hydroelastic_modulus: 1.0e+7
  # Rigid pads against the compliant box: a rigid-compliant contact
  # surface instead of two compliant volumes intersected each step (issue
  # 11: the step in contact -23 % instructions; hold.yaml keeps its
  # fidelity).
  pad_hydroelastic: rigid
  hunt_crossley_dissipation: 10.0
  place_target_xy: [0.68, 0.0]
planner:
  # Each pad starts this far outside its grab face.
  standoff: 0.005
operator:
  enabled: true
  sway_amplitude: 0.002
  sway_yaw_deg: 0.2
  pushes:
  - time_s: 2.0
    force: [-20.0, 0.0, 0.0]
    duration_s: 0.3
grasp:
  min_normal_force: 2.0
  max_normal_force: 150.0
  friction_margin: 0.3
  torsion_coefficient: 0.01
  cop_limits: [0.02, 0.02]
  cone: socp
  # The QP of eq. (27) every 5 ms, the law (25) every 1 ms (u1c held in
  # between): slip and the predicted squeeze as with a 1 ms QP (issue 11).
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
hold:
  switch_time_s: 0.3
  carry_start_s: 11.0
  carry_duration_s: 3.0
  lower_duration_s: 2.0
  place_press_m: 0.003

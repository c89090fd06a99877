# The free-space phase (issue 4): the person carries the box in; the
# virtual-object planner (eqs. 14-16), the centralised IK of both arms and
# the joint impedance controller (eq. 18) bring the pads to a few millimetres
# off the grab faces, together, while the box still moves; they then follow
# its sway.  No contact controller: the pads wait at standoff.
#   drake-handover run scenarios/reach.yaml --out results/reach
#   drake-handover run scenarios/reach.yaml --meshcat
#   drake-handover run scenarios/reach.yaml --html results/reach.html
kind: reach
seed: 0
duration_s: 5.0
plant:
  time_step: 0.001
  discrete_contact_approximation: sap
  contact_model: hydroelastic_with_fallback
world:
  left_arm:
    xyz: [0.1, 0.4, 0.0]
    q0: [0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  right_arm:
    xyz: [0.1, -0.4, 0.0]
    q0: [-0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  box_xyz: [1.6, 0.0, 1.0]
operator:
  enabled: true
mocap:
  rate_hz: 240.0
  noise_std: 0.001
planner:
  standoff: 0.005
  # gamma = (1 + (k r^2)^3)^(-1/6), r = ||x_o - x_IC|| ("saturating",
  # n = 6): gamma r rises monotonically to D = 1/sqrt(k) = 8 cm, so the
  # virtual object waits at most 8 cm out toward the approaching box and
  # then retreats with it, never going out to meet it; gamma > 0.97 within
  # 6 cm, so it sits on the box wherever in the hand-over region (+-4 cm)
  # the person stops.  (The authors' exp(-0.1 r^2) puts the virtual object
  # at 90 % of the way to a box still 1 m out, beyond an iiwa's reach;
  # exp(-12 r^2) made it go 12 cm out to meet the box, where the elbow is
  # nearly stretched, and the pads flew past the box and fell 2-6 cm behind.)
  gamma: saturating
  gamma_gain: 156.25
  gamma_power: 6.0
  # A1 = -100 I, A2 = -20 I: critically damped at w = 10 rad/s.
  object_stiffness: 100.0
  object_damping: 20.0
  arm_stiffness: 100.0
  arm_damping: 20.0
  # Coupling gain c of U_i: 1 = eq. (15) as printed.  With the saturating
  # gamma the reference no longer outruns the arms, and c = 1 gives the
  # smallest arrival gaps (c = 3, needed with exp, held the virtual object
  # 1 cm behind the box while one elbow was at its speed limit).
  coupling: 1.0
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

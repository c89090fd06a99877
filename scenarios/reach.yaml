# The free-space phase: the person carries the box in; the
# virtual-object planner (eqs. 14-16), the centralised IK of both arms and
# the joint impedance controller (eq. 18) bring the pads to a few millimetres
# off the grab faces, together, while the box still moves; they then follow
# its sway.  No contact controller: the pads wait at standoff.
#   drake-handover run scenarios/reach.yaml --out results/reach
#   drake-handover run scenarios/reach.yaml --meshcat
#   drake-handover run scenarios/reach.yaml --html results/reach.html
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: reach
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
  # The left arm's mount (the arm on +y).
  left_arm:
    # Base position [x, y, z] in metres, each in [-10, 10].
    xyz: [0.1, 0.4, 0.0]
    # Initial (and held) joint positions q1..q7 in radians, each in [-3.14159, 3.14159] (+-pi) and within the model's joint limits (checked when the world is built).
    q0: [0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  # The right arm's mount (the arm on -y).
  right_arm:
    # Base position [x, y, z] in metres, each in [-10, 10].
    xyz: [0.1, -0.4, 0.0]
    # Initial (and held) joint positions q1..q7 in radians, each in [-3.14159, 3.14159] (+-pi) and within the model's joint limits (checked when the world is built).
    q0: [-0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  # Initial box position [x, y, z] in metres.
  box_xyz: [1.6, 0.0, 1.0]
# The simulated person.
operator:
  # Whether the person carries the box at all.
  enabled: true
# The motion capture.
mocap:
  # Sampling rate in Hz (> 0); 240 in the paper.
  rate_hz: 240.0
  # Gaussian noise std per axis on each marker, metres (>= 0).
  noise_std: 0.001
# The virtual-object planner.
planner:
  # Standoff of each pad from its face before contact, metres (>= 0).
  standoff: 0.005
  # The coordination parameter gamma: exp (the authors'), rational, tanh, saturating or constant.
  gamma: saturating
  # k of gamma = exp(-k r^2), 1/(1 + k r^2) or tanh(sqrt(k) r)/(sqrt(k) r), 1/m^2 (> 0); the authors' 0.1.
  gamma_gain: 156.25
  # n of gamma: saturating, (1 + (k r^2)^(n/2))^(-1/n): the knee's sharpness (>= 4).
  gamma_power: 6.0
  # Object stiffness a1 (A1 = -a1 I of eq. 14), 1/s^2 (> 0).
  object_stiffness: 100.0
  # Object damping a2 (A2 = -a2 I of eq. 14), 1/s (> 0).
  object_damping: 20.0
  # Arm tracking stiffness a1R (A1R = -a1R I of eqs. 15-16), 1/s^2 (> 0).
  arm_stiffness: 100.0
  # Arm tracking damping a2R (A2R = -a2R I of eqs. 15-16), 1/s (> 0).
  arm_damping: 20.0
  # Coupling gain c of U_i (our reading of eq. 15; 1 = as printed; >= 0).
  coupling: 1.0
  # Extra lateral opening of the pads while far from the object, metres (>= 0).
  opening: 0.08
  # Object-to-virtual-object distance at which the opening is full, metres (> 0).
  opening_distance: 0.15
# The free-space joint impedance controller.
impedance:
  # K_d diagonal, one per joint (7 entries, shared by both arms; > 0).
  stiffness: [400.0, 400.0, 400.0, 400.0, 400.0, 400.0, 400.0]
  # D_d diagonal, one per joint (7 entries; > 0).
  damping: [40.0, 40.0, 40.0, 40.0, 40.0, 40.0, 40.0]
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

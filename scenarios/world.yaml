# The dual-arm world: two iiwa14-class arms hold a posture under
# gravity compensation while the person carries the 0.4 m box toward them,
# and the mocap samples the box's grab points.
#   drake-handover run scenarios/world.yaml            # headless, fast
#   drake-handover run scenarios/world.yaml --meshcat  # live, real time
#   drake-handover run scenarios/world.yaml --html results/world.html
# The job this scenario runs: paper_1d, world, reach, hold, handover or takeback.
kind: world
# The seed of every random draw (>= 0).
seed: 0
# The simulated time limit, s.
duration_s: 4.0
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
  # The arm model, a package:// URL or a path relative to models/.
  arm_model: package://drake_handover/iiwa14/iiwa14.urdf
  # The static scenery's model directives (table, floor), a package:// URL or a path relative to models/; the arms are added from arm_model.
  directives: package://drake_handover/handover_scene.dmd.yaml
  # The left arm's mount (the arm on +y).
  left_arm:
    # Base position [x, y, z] in metres, each in [-10, 10].
    xyz: [0.1, 0.4, 0.0]
    # Base orientation [roll, pitch, yaw] in degrees, each in [-360, 360].
    rpy_deg: [0.0, 0.0, 0.0]
    # Initial (and held) joint positions q1..q7 in radians, each in [-3.14159, 3.14159] (+-pi) and within the model's joint limits (checked when the world is built).
    q0: [0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  # The right arm's mount (the arm on -y).
  right_arm:
    # Base position [x, y, z] in metres, each in [-10, 10].
    xyz: [0.1, -0.4, 0.0]
    # Base orientation [roll, pitch, yaw] in degrees, each in [-360, 360].
    rpy_deg: [0.0, 0.0, 0.0]
    # Initial (and held) joint positions q1..q7 in radians, each in [-3.14159, 3.14159] (+-pi) and within the model's joint limits (checked when the world is built).
    q0: [-0.35, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0]
  # Box size [x, y, z] in metres (each in (0, 1]).
  box_size: [0.3, 0.4, 0.3]
  # Box mass in kg (> 0; at most 28: what the two arms can carry).
  box_mass: 1.5
  # Initial box position [x, y, z] in metres.
  box_xyz: [1.6, 0.0, 1.0]
  # The pads' Coulomb friction (> 0). Drake combines two surfaces' mu as 2ab/(a+b): pad on box is 1.0 with the defaults.
  pad_friction: 1.0
  # The box's Coulomb friction (> 0).
  box_friction: 1.0
  # Coulomb friction of everything else: table, floor, arm links (> 0).
  friction: 0.5
  # The pads' hydroelastic modulus, Pa (> 0): compliant-hydroelastic pads.
  pad_hydroelastic_modulus: 2.0e+6
  # The box's hydroelastic modulus, Pa (> 0): a compliant-hydroelastic box.
  box_hydroelastic_modulus: 1.0e+7
  # Hunt-Crossley dissipation of the pads and the box, s/m (>= 0).
  hunt_crossley_dissipation: 10.0
  # Point-contact stiffness of the pads and the box, N/m (> 0), used where contact falls back to (or is configured as) point contact.
  point_stiffness: 1.0e+5
  # The `world` job's hold about q0 on top of gravity compensation, tau = -tau_g + M(q)(K (q0 - q) - D v): K in 1/s^2 (>= 0).
  hold_stiffness: 100.0
  # The `world` job's hold damping D in 1/s (>= 0).
  hold_damping: 20.0
  # Place target [x, y] in metres, world frame; must lie on the table top (checked when the world is built; the default table spans x in [0.35, 0.95], y in [-0.5, 0.5]).
  place_target_xy: [0.68, 0.0]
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
  # Marker offset inside the box from each grab face, metres (>= 0); 0.17 in the paper.
  marker_offset: 0.17
# Meshcat.
visualization:
  # Real-time rate when Meshcat is live (> 0).
  realtime_rate: 1.0
  # Publish period of the visualizer, seconds (> 0).
  publish_period_s: 0.03125
  # Draw contact forces (Drake's ContactVisualizer) in Meshcat.
  show_contacts: true

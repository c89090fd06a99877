"""Scenario sections of the controllers and the jobs' timelines: the
virtual-object planner (eqs. 14-16), the joint impedance (eq. 18), the
centralised IK, the contact controller (eqs. 19-27), the hold and hand-over
phases, the metrics' ground-truth limits and Meshcat.  Each field's doc
comment states what its `spec` allows (fields.py checks it).  Layer: bottom.
"""

import typing
from dataclasses import dataclass

from drake_handover.scenario.fields import spec
from drake_handover.errors import fail

GAMMAS = ("exp", "rational", "tanh", "saturating", "constant")


@dataclass
class PlannerConfig:
    """The virtual-object planner of eqs. (14)-(16) (planning/virtual_object_dynamics.py)."""
    # Standoff of each pad from its face before contact, metres (>= 0).
    standoff: float = spec(0.005, ge=0)
    # The prior of the intercept point x_IC [x, y, z], metres; None: operator.handover_xyz.
    # (list, not typing.List: pydrake instantiates the Optional's inner type.)
    intercept_xyz: typing.Optional[list[float]] = spec(None, length=3)
    # Estimate x_IC from the box's motion (intercept.py), or keep it at the prior (the paper).
    intercept_estimated: bool = True
    # Bandwidth w_n of the intercept estimate's critically damped filter, rad/s (> 0).
    intercept_bandwidth: float = spec(4.0, gt=0)
    # Box speed below which it counts as at rest (x_IC goes to it), m/s (> 0).
    rest_speed: float = spec(0.05, gt=0)
    # Time at rest before the IK checks that both arms can grasp the box there, seconds (>= 0).
    rest_dwell_s: float = spec(0.2, ge=0)
    # Time at rest out of reach before the arms go back to their start posture, seconds (>= 0).
    out_of_reach_dwell_s: float = spec(1.0, ge=0)
    # How far the box must move from where it rested to be checked again, metres (> 0).
    recheck_distance: float = spec(0.05, gt=0)
    # Box speed above which x_IC goes to the point of the box's line of travel nearest the prior, m/s (>= 0; 0: x_IC stays at the prior until the box rests).
    intercept_travel_speed: float = spec(0.15, ge=0)
    # How long the box must travel above that speed before x_IC follows its line, seconds (>= 0).
    intercept_travel_dwell_s: float = spec(0.1, ge=0)
    # The coordination parameter gamma: exp (the authors'), rational, tanh, saturating or constant.
    gamma: str = spec("exp", choices=GAMMAS)
    # k of gamma = exp(-k r^2), 1/(1 + k r^2) or tanh(sqrt(k) r)/(sqrt(k) r), 1/m^2 (> 0); the authors' 0.1.
    gamma_gain: float = spec(0.1, gt=0)
    # gamma for gamma: constant, in (0, 1].
    gamma_value: float = spec(0.5, gt=0, le=1)
    # n of gamma: saturating, (1 + (k r^2)^(n/2))^(-1/n): the knee's sharpness (>= 4).
    gamma_power: float = spec(6.0, ge=4)
    # Object stiffness a1 (A1 = -a1 I of eq. 14), 1/s^2 (> 0).
    object_stiffness: float = spec(16.0, gt=0)
    # Object damping a2 (A2 = -a2 I of eq. 14), 1/s (> 0).
    object_damping: float = spec(8.0, gt=0)
    # Arm tracking stiffness a1R (A1R = -a1R I of eqs. 15-16), 1/s^2 (> 0).
    arm_stiffness: float = spec(100.0, gt=0)
    # Arm tracking damping a2R (A2R = -a2R I of eqs. 15-16), 1/s (> 0).
    arm_damping: float = spec(20.0, gt=0)
    # Coupling gain c of U_i (our reading of eq. 15; 1 = as printed; >= 0).
    coupling: float = spec(1.0, ge=0)
    # Clip on the virtual object's and the pads' reference accelerations, m/s^2 (> 0).
    max_accel: float = spec(20.0, gt=0)
    # The planner's update period, seconds (> 0); it reads the 240 Hz mocap, and its consumers (IK, supervisor) tick at ik.period_s.
    period_s: float = spec(0.001, gt=0)
    # The time of the planner's first update, seconds (>= 0); then every period_s.
    offset_s: float = spec(0.0, ge=0)
    # Steps of the mocap filter and of eq. (14) in each update, of period_s / substeps each (>= 1; at most 1000).
    substeps: int = spec(1, ge=1, cap=1000,
                         why="each substep costs the same Python work")
    # Mocap filter: process noise (jerk std), m/s^3 (> 0).
    filter_jerk_std: float = spec(50.0, gt=0)
    # Mocap filter: reject samples this many sigmas off the prediction (0 disables; >= 0).
    filter_gate: float = spec(0.0, ge=0)
    # Mocap filter: decay time of the predicted acceleration in a dropout, s (> 0).
    filter_accel_decay_s: float = spec(0.3, gt=0)
    # Mocap filter: decay time of the predicted velocity in a long dropout, s (> 0).
    filter_velocity_decay_s: float = spec(1.0, gt=0)
    # Mocap filter: after this long without a valid sample it holds the box (velocity, acceleration 0), s (> 0).
    filter_hold_s: float = spec(0.05, gt=0)
    # Extra lateral opening of the pads while far from the object, metres (>= 0).
    opening: float = spec(0.08, ge=0)
    # Object-to-virtual-object distance at which the opening is full, metres (> 0).
    opening_distance: float = spec(0.15, gt=0)
    # The least clearance of a waiting pad outside the incoming box's grab face beyond the standoff, scaled by the opening left, metres (>= 0; 0: none; planning/pad_clearance.py).
    face_clearance: float = spec(0.02, ge=0)


@dataclass
class ImpedanceConfig:
    """The joint impedance controller of eq. (18) (impedance.py)."""
    # K_d diagonal, one per joint (7 entries, shared by both arms; > 0).
    stiffness: typing.List[float] = spec([400.0] * 7, length=7, gt=0)
    # D_d diagonal, one per joint (7 entries; > 0).
    damping: typing.List[float] = spec([40.0] * 7, length=7, gt=0)
    # K_i diagonal of an added integral action on q - q_d, one per joint, 1/s^3 (7 entries; >= 0; 0: none, eq. 18 as printed).
    integral_gain: typing.List[float] = spec([0.0] * 7, length=7, ge=0)


@dataclass
class GraspConfig:
    """The projected inverse dynamics controller of eqs. (19)-(27)."""
    # Minimum normal force per pad in the QP of eq. (27), newtons (>= 0).
    min_normal_force: float = spec(2.0, ge=0)
    # Maximum normal force per pad (do not crush the box), newtons (> min_normal_force).
    max_normal_force: float = spec(150.0, gt="min_normal_force")
    # The controller's friction coefficient mu of eq. (27) (> 0); None: Drake's
    # combination 2ab/(a+b) of world.pad_friction and world.box_friction.
    friction: typing.Optional[float] = spec(None, gt=0)
    # Safety factor on mu used by the QP, in (0, 1]: the QP holds the box
    # with margin * mu (1 puts the predicted wrench on the cone's surface).
    # The margin also covers unmodelled loads (a push): SAP's regularised
    # friction creeps when the shear nears the cone (0.4 let a 20 N push
    # creep 6 mm; 0.3 keeps it under 3 mm).
    friction_margin: float = spec(0.3, gt=0, le=1)
    # Torsional coefficient gamma of eq. (27), metres (>= 0): |m_z| <= gamma f_z.
    torsion_coefficient: float = spec(0.01, ge=0)
    # Centre-of-pressure limits [dx, dy] of eq. (27), metres (each in [0, 0.05]:
    # at most the pad's half-size): |m_y| <= dx f_z, |m_x| <= dy f_z.
    cop_limits: typing.List[float] = spec([0.02, 0.02], length=2, ge=0, le=0.05)
    # Friction cone of the QP: socp (exact cone, Clarabel) or pyramid (8 facets, OSQP).
    cone: str = spec("socp", choices=("socp", "pyramid"))
    # Period of the QP of eq. (27), seconds (> 0): between solves the last u1c is held
    # and projected by each step's (I - P) of eq. (25); the law runs every 1 ms.
    qp_period_s: float = spec(0.001, gt=0)
    # Weight w_m of an added cost w_m sum |m_i|^2 on the pads' predicted moments,
    # 1/(N m)^2 relative to the torque cost (>= 0; 0 is the paper's cost).
    moment_weight: float = spec(10.0, ge=0)
    # Object mass the controller assumes, kg (> 0); None: world.box_mass.
    object_mass: typing.Optional[float] = spec(None, gt=0)
    # Object impedance K_d of eq. (26), translation, N/m (> 0).
    translational_stiffness: float = spec(1500.0, gt=0)
    # Object impedance D_d of eq. (26), translation, N s/m (>= 0).
    translational_damping: float = spec(150.0, ge=0)
    # Object impedance K_d of eq. (26), rotation, N m/rad (> 0).
    rotational_stiffness: float = spec(40.0, gt=0)
    # Object impedance D_d of eq. (26), rotation, N m s/rad (>= 0).  Keep it
    # small: about the grasp axis the pads alone have ~0.003 kg m^2, and a
    # 1 kHz loop is stable only for D_d * 1 ms below about that inertia.
    rotational_damping: float = spec(2.0, ge=0)
    # Null-space posture stiffness of the two elbow self-motions, N m/rad (>= 0; added).
    null_stiffness: float = spec(5.0, ge=0)
    # Null-space joint damping, N m s/rad (>= 0; added).
    null_damping: float = spec(3.0, ge=0)
    # Damping of the pads' relative (internal) translation, N s/m (>= 0; added):
    # it damps the pads' closing onto the box and vanishes in a rigid grasp.
    internal_translational_damping: float = spec(400.0, ge=0)
    # Damping of the pads' relative (internal) rotation, N m s/rad (>= 0; added).
    internal_rotational_damping: float = spec(0.5, ge=0)
    # Grip-load coupling (grip_load.py, added): the momentum observer's pad wrenches
    # make a second load case of the QP of eq. (27), so the squeeze follows a push.
    grip_load_coupling: bool = False
    # Bandwidth K of that momentum observer (support.py eq. (1)), 1/s (in (0, 1000): K times the 1 ms period below 1).
    # 100 lags a step push ~10 ms; 300 made the hold job's squeeze collapse and drop the box.
    load_observer_gain: float = spec(100.0, gt=0, lt=1000)
    # Safety factor on mu in the load case, in (0, 1]: the observed load is known, so
    # it needs less margin than friction_margin's cover for unmodelled loads.
    load_friction_margin: float = spec(0.6, gt=0, le=1)
    # Ramp-down time of the load case after the load goes away (grip_load eq. (4)), s (> 0).
    load_ramp_down_s: float = spec(0.5, gt=0)
    # Measure the carried mass (carried_load.py, added; needs grip_load_coupling): from
    # the switch, object_mass is only the prior; the law's object mass is the observer's
    # vertical pad load over g, low-passed, until it has converged after the person let go.
    estimate_mass: bool = False
    # Time constant tau_m of that low-pass (carried_load eq. (2)), s (> 0).
    mass_time_constant_s: float = spec(0.1, gt=0)
    # The person has let go when lifting the box raises the measured load by less than
    # this per metre of lift (carried_load eq. (3); a hand's grip is ~2000), N/m (> 0).
    release_stiffness: float = spec(300.0, gt=0)
    # The least friction the box may have (> 0; null: the cones' mu alone): each pad
    # squeezes at least the (measured) weight over 2 friction_margin friction_floor,
    # capped at 0.9 max_normal_force (docs/paper_reading.md, "A box of unknown weight").
    friction_floor: typing.Optional[float] = spec(None, gt=0)

    def constraints(self, path: str) -> None:
        # The measured mass is the grip-load observer's load.
        if self.estimate_mass and not self.grip_load_coupling:
            fail(f"{path}.estimate_mass", self.estimate_mass,
                 f"false unless {path}.grip_load_coupling is true (the "
                 "carried mass is that observer's load)")


@dataclass
class VisualizationConfig:
    """Meshcat options."""
    # Real-time rate when Meshcat is live (> 0).
    realtime_rate: float = spec(1.0, gt=0)
    # Publish period of the visualizer, seconds (> 0).
    publish_period_s: float = spec(1.0 / 32.0, gt=0)
    # Draw contact forces (Drake's ContactVisualizer) in Meshcat.
    show_contacts: bool = True
    # Radius of the overlay spheres (grab points, mocap, pads), metres (> 0).
    overlay_radius: float = spec(0.015, gt=0)


@dataclass
class HoldConfig:
    """The hold job's timeline (hold.py): switch, hold, push, carry, place."""
    # t0: the switch to the contact controller is forced at this time, s (>= 0).
    switch_time_s: float = spec(0.3, ge=0)
    # After the switch the arms lift the box this much to take it from the
    # person (who lets go when they feel it), m (in [0, 0.2]).
    lift_m: float = spec(0.02, ge=0, le=0.2)
    # The lift starts this long after the switch, s (>= 0) ...
    lift_delay_s: float = spec(0.2, ge=0)
    # ... and lasts this long, s (> 0).
    lift_duration_s: float = spec(0.5, gt=0)
    # When the arms start carrying the box to the place target, s
    # (> switch_time_s + lift_delay_s + lift_duration_s).
    carry_start_s: float = spec(
        11.0, gt=("switch_time_s", "lift_delay_s", "lift_duration_s"))
    # Duration of the carry to above the target (at the hold height), s (> 0).
    carry_duration_s: float = spec(3.0, gt=0)
    # Duration of the lowering onto the table, s (> 0).
    lower_duration_s: float = spec(2.0, gt=0)
    # The lowering aims this far below the box's resting height, m (in [0, 0.05]): a light press.
    place_press_m: float = spec(0.003, ge=0, le=0.05)
    # Period of the logs (forces, poses) behind the metrics and plots, s (> 0).
    log_period_s: float = spec(0.005, gt=0)


@dataclass
class IkConfig:
    """The centralised differential IK of both arms (systems/ik.py)."""
    # QP period h, seconds (> 0); the reference is interpolated in between.
    period_s: float = spec(0.005, gt=0)
    # Pad position error gain k_p of the commanded velocity, 1/s (> 0).
    position_gain: float = spec(20.0, gt=0)
    # Pad normal alignment gain k_r, 1/s (> 0).
    rotation_gain: float = spec(10.0, gt=0)
    # Clamp on each pad's commanded linear speed, m/s (> 0).
    max_speed: float = spec(1.0, gt=0)
    # Clamp on each pad's commanded angular speed, rad/s (> 0).
    max_angular_speed: float = spec(3.0, gt=0)
    # Joint-centering gain toward the arms' q0, 1/s (>= 0).
    posture_gain: float = spec(1.0, ge=0)
    # Safety distance of the CollisionConstraint (arm-arm, arm-table), metres (> 0).
    safety_distance: float = spec(0.03, gt=0)
    # The least distance of the arm links (but the pads' link 7) from the box the mocap sees, while the arms wait and close, metres (>= 0; 0: the box is no obstacle).
    box_clearance: float = spec(0.01, ge=0)
    # Pairs farther than this are ignored by the CollisionConstraint, metres (> safety_distance).
    influence_distance: float = spec(0.15, gt="safety_distance")
    # Joint limit margin where the velocity limit reaches 0, rad (>= 0).
    joint_min_margin: float = spec(0.05, ge=0)
    # Joint limit margin where the velocity limit is restored, rad (> joint_min_margin).
    joint_influence_margin: float = spec(0.25, gt="joint_min_margin")
    # Scale on the model's joint velocity limits, in (0, 1].
    velocity_limit_scale: float = spec(1.0, gt=0, le=1)
    # Feed qdd_d = (v[k] - v[k-1]) / h to the impedance controller (else 0).
    acceleration_feedforward: bool = True
    # Horizon T of the linearised collision constraint phi + dphi/dq v T >= phi_s, s (> 0).
    collision_horizon_s: float = spec(0.05, gt=0)
    # Joint-centering posture: q0 (the start) or handover (pads at standoff on a box at x_IC).
    centering_posture: str = spec("handover", choices=("q0", "handover"))


@dataclass
class HandoverConfig:
    """The hand-over job's phases (handover.py, systems/phase_supervisor.py):
    close onto the box, hold, carry, place, release, retreat."""
    # Closing starts once both pads are within this of their standoff targets, m (> 0).
    close_tolerance_m: float = spec(0.01, gt=0)
    # ... and the box (the planner's filtered estimate) moves slower than this, m/s (> 0);
    # that estimate is noisy (a swaying box: median 0.02, 99th percentile 0.12 m/s).
    close_max_speed: float = spec(0.15, gt=0)
    # ... and both pads' window-mean tangential offsets from their grab points are below this, m (> 0).
    align_tolerance_m: float = spec(0.0015, gt=0)
    # ... unless they have been near and slow this long without aligning, s (>= 0).
    align_timeout_s: float = spec(1.0, ge=0)
    # ... continuously for this long, s (>= 0).
    close_dwell_s: float = spec(0.1, ge=0)
    # Duration of the closing ramp from the standoff into the faces, s (> 0).
    close_duration_s: float = spec(0.5, gt=0)
    # The closing aims this far inside each grab face: a light squeeze, m (in [0, 0.02]).
    squeeze_m: float = spec(0.003, ge=0, le=0.02)
    # After the switch to contact the arms lift the box this much, m (in [0, 0.2]).
    lift_m: float = spec(0.02, ge=0, le=0.2)
    # The lift starts this long after the switch, s (>= 0) ...
    lift_delay_s: float = spec(0.2, ge=0)
    # ... and lasts this long, s (> 0).
    lift_duration_s: float = spec(0.5, gt=0)
    # With grasp.estimate_mass the lift goes on in steps of lift_m until the person has
    # let go (measured), up to this height in all, m (>= lift_m; null: one step).
    lift_max_m: typing.Optional[float] = spec(None, ge="lift_m")
    # The carry to the place target starts this long after the switch, s
    # (> lift_delay_s + lift_duration_s; leave time for the release and pushes).
    carry_delay_s: float = spec(2.0, gt=("lift_delay_s", "lift_duration_s"))
    # Duration of the carry to above the target (at the lifted height), s (> 0).
    carry_duration_s: float = spec(2.5, gt=0)
    # Duration of the lowering onto the table, s (> 0).
    lower_duration_s: float = spec(1.5, gt=0)
    # The lowering aims this far below the box's resting height, m (in [0, 0.05]).
    place_press_m: float = spec(0.003, ge=0, le=0.05)
    # Wait after the lowering before the commanded release, s (>= 0).
    settle_s: float = spec(0.3, ge=0)
    # On release each pad backs off this far along its normal, m (>= 0) ...
    retreat_opening_m: float = spec(0.1, ge=0)
    # ... and both rise this much, m (>= 0) ...
    retreat_lift_m: float = spec(0.1, ge=0)
    # ... over this long, s (> 0).
    retreat_duration_s: float = spec(1.5, gt=0)
    # The run ends this long after the retreat is done (s, >= 0), or at duration_s if that comes first: duration_s is the time limit, not the length.
    end_after_retreat_s: float = spec(0.5, ge=0)
    # After an exit from contact while holding, the box is between the held pads while both grab points are within this of them along their normals, m (> 0) ...
    regrasp_tolerance_m: float = spec(0.02, gt=0)
    # ... and within this across them (the pads still on the faces), m (> 0).
    regrasp_tangential_m: float = spec(0.05, gt=0)
    # On the re-entry into contact the object reference blends into the timeline over this long, s (> 0).
    regrasp_blend_s: float = spec(0.5, gt=0)
    # ... and the held pads re-close this far inside the faces, m (in [0, 0.05]) ...
    regrasp_squeeze_m: float = spec(0.01, ge=0, le=0.05)
    # ... over this long, s (> 0).
    regrasp_close_s: float = spec(0.05, gt=0)
    # ... and each pad's reference is offset by its joint-impedance compliance times the force that holds the box (this times the least squeeze that holds its weight by friction, plus half the weight; >= 0; 0: no offset).
    regrasp_force_safety: float = spec(0.0, ge=0)
    # Period of the logs behind the metrics and Fig. 5, s (> 0).
    log_period_s: float = spec(0.002, gt=0)


@dataclass
class MetricsConfig:
    """The ground truth behind the metrics of reach, hold and hand-over:
    one vocabulary, one set of limits (scene/truth.py)."""
    # A pad truly touches the box when its contact force (contact results) exceeds this, N (> 0).
    touch_force_n: float = spec(0.2, gt=0)
    # An entry into contact is false when either pad's true gap to its face exceeds this, m (> 0).
    false_gap_m: float = spec(0.01, gt=0)
    # Slip is measured from this long after the person lets go, s (>= 0).
    slip_reference_delay_s: float = spec(0.1, ge=0)
    # The box is dropped when it moves more than this relative to a pad while held, m (> 0).
    drop_slip_m: float = spec(0.03, gt=0)
    # The box rests on the table when its centre is within this of its resting height, m (> 0).
    rest_tolerance_m: float = spec(0.01, gt=0)
    # A placement succeeds when the box's centre ends within this of the place target (xy), m (> 0).
    place_tolerance_m: float = spec(0.02, gt=0)


"""Typed scenario configuration, loaded from YAML.

One `Scenario` dataclass tree describes a whole run: which job it is
(`kind`), the seed, and one section per block of the diagram.  It is loaded
with `pydrake.common.yaml.yaml_load_typed` (as in Drake's
`examples/hardware_sim`), then checked by `Scenario.validate()`, because
`__post_init__` runs before the YAML values land.

Every field has a one-line doc comment.  Each section owns a `validate(path)`
method that raises `ScenarioError` naming the field (dotted path) and the
allowed range.  Layer: bottom.  This module imports no diagram and no system.
"""



import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig
from pydrake.systems.analysis import SimulatorConfig


from drake_handover.errors import (  # noqa: F401  (re-exported)
    ScenarioError, check_choice, check_length, check_range)


# ---------------------------------------------------------------------------
# The confidence criterion and the selector rules (eqs. 2, 5-9).
# ---------------------------------------------------------------------------

PROBABILITY_MODELS = ("paper_normal", "paper_chi", "posterior")
SELECTOR_RULES = ("confidence", "threshold", "debounce", "moving_average")


@dataclass
class ConfidenceConfig:
    """The windowed confidence estimator of eq. (8) (NOTES.md)."""
    # T_k: the number of valid samples in the window (>= 2).
    window: int = 30
    # delta: the contact distance threshold of eqs. (2) and (8), in metres (> 0).
    delta: float = 0.02
    # sigma~ per axis of the relative vector (>= 0); None derives it from the
    # sensors' noise, sqrt(sigma_system^2 + sigma_agent^2).
    noise_std: typing.Optional[float] = None
    # Estimate sigma~ from the window's sample covariance instead (needs window > d).
    estimate_noise: bool = False
    # Outlier gate k: reject a sample farther than k*sigma~ from the window
    # median (0 disables; else > 0).
    outlier_gate: float = 0.0

    def validate(self, path: str) -> None:
        check_range(f"{path}.window", self.window, 2)
        check_range(f"{path}.delta", self.delta, 0.0, lo_open=True)
        if self.noise_std is not None:
            check_range(f"{path}.noise_std", self.noise_std, 0.0)
        check_range(f"{path}.outlier_gate", self.outlier_gate, 0.0)


@dataclass
class RuleConfig:
    """One switching rule: the paper's criterion (eq. 9) or a baseline."""
    # A short name for tables and plots.
    name: str = "posterior_hysteresis"
    # confidence (eq. 9), threshold (eq. 2), debounce, or moving_average.
    selector: str = "confidence"
    # For selector=confidence: paper_normal, paper_chi or posterior.
    model: str = "posterior"
    # delta_p: enter contact when P > entry_threshold; in (0, 1).
    entry_threshold: float = 0.99
    # delta_p_exit: leave contact when P <= exit_threshold; in [0, entry_threshold].
    # Equal to entry_threshold is the paper's rule exactly.
    exit_threshold: float = 0.5
    # Minimum time in a mode before the next switch, in seconds (>= 0).
    min_dwell_s: float = 0.0
    # For selector=debounce: consecutive samples within delta needed (>= 1).
    debounce_samples: int = 10
    # For selector=moving_average: samples averaged (>= 1).
    moving_average_samples: int = 30

    def validate(self, path: str) -> None:
        check_choice(f"{path}.selector", self.selector, SELECTOR_RULES)
        check_choice(f"{path}.model", self.model, PROBABILITY_MODELS)
        check_range(f"{path}.entry_threshold", self.entry_threshold, 0.0, 1.0,
                    lo_open=True, hi_open=True)
        check_range(f"{path}.exit_threshold", self.exit_threshold, 0.0,
                    self.entry_threshold)
        check_range(f"{path}.min_dwell_s", self.min_dwell_s, 0.0)
        check_range(f"{path}.debounce_samples", self.debounce_samples, 1)
        check_range(f"{path}.moving_average_samples",
                    self.moving_average_samples, 1)


# ---------------------------------------------------------------------------
# The paper's 1-D example (eqs. 10-11, Fig. 2).
# ---------------------------------------------------------------------------

@dataclass
class Example1dCase:
    """One case of the 1-D example: a rule and a noise level."""
    # A short name for the case (used in metrics and figure panels).
    name: str = "noisy_confidence"
    # The name of a rule in Example1dConfig.rules.
    rule: str = "posterior_hysteresis"
    # Measurement noise std on both x and x^e (>= 0).
    noise_std: float = 0.007


@dataclass
class Example1dConfig:
    """The 1-D system of eq. (10) and agent of eq. (11)."""
    # x(0) of eq. (10).
    x0: float = 0.1
    # x^e(0) of eq. (11).
    xe0: float = 0.0
    # Agent velocity of eq. (11), x^e' (per second).
    agent_velocity: float = 0.1
    # Sensor sampling period in seconds, in (0, 1].
    sample_period_s: float = 0.001
    # Measurement noise std on x and x^e, for Monte Carlo and the default
    # case (>= 0).
    noise_std: float = 0.007
    # The rules the cases may name (Monte Carlo uses montecarlo_rules).
    rules: typing.List[RuleConfig] = field(default_factory=list)
    # The cases `run` simulates (Fig. 2 has four); empty: one case with the
    # scenario's `rule` at noise_std.
    cases: typing.List[Example1dCase] = field(default_factory=list)

    def validate(self, path: str) -> None:
        check_range(f"{path}.x0", self.x0, -10.0, 10.0)
        check_range(f"{path}.xe0", self.xe0, -10.0, 10.0)
        check_range(f"{path}.agent_velocity", self.agent_velocity, -10.0, 10.0)
        check_range(f"{path}.sample_period_s", self.sample_period_s, 0.0, 1.0,
                    lo_open=True)
        check_range(f"{path}.noise_std", self.noise_std, 0.0)
        names = [r.name for r in self.rules]
        for i, rule in enumerate(self.rules):
            rule.validate(f"{path}.rules[{i}]")
        if len(set(names)) != len(names):
            raise ScenarioError(f"{path}.rules has duplicate names: {names}")
        case_names = [c.name for c in self.cases]
        if len(set(case_names)) != len(case_names):
            raise ScenarioError(
                f"{path}.cases has duplicate names: {case_names}")
        for i, case in enumerate(self.cases):
            check_choice(f"{path}.cases[{i}].rule", case.rule, names)
            check_range(f"{path}.cases[{i}].noise_std", case.noise_std, 0.0)


# ---------------------------------------------------------------------------
# The dual-arm world (issue: the world).  Sections owned by the world blocks.
# ---------------------------------------------------------------------------

# A "ready" posture: upper arm nearly vertical, forearm forward, the pad
# 0.6 m in front of the base at 0.64 m height, its normal along +x; the
# left arm turned 0.35 rad outward (+y), the right arm mirrored, so that the
# person can bring the 0.4 m box in between without touching them.
READY_POSTURE = (0.0, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0)
READY_POSTURE_LEFT = (0.35,) + READY_POSTURE[1:]
READY_POSTURE_RIGHT = (-0.35,) + READY_POSTURE[1:]


@dataclass
class ArmMount:
    """Where one arm's base is welded, in the world frame."""
    # Base position [x, y, z] in metres.
    xyz: typing.List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Base orientation [roll, pitch, yaw] in degrees.
    rpy_deg: typing.List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Initial (and held) joint positions q1..q7 in radians, within the
    # model's joint limits (checked when the world is built).
    q0: typing.List[float] = field(
        default_factory=lambda: list(READY_POSTURE))

    def validate(self, path: str) -> None:
        check_length(f"{path}.xyz", self.xyz, 3)
        check_length(f"{path}.rpy_deg", self.rpy_deg, 3)
        check_length(f"{path}.q0", self.q0, 7)
        for i, v in enumerate(self.xyz):
            check_range(f"{path}.xyz[{i}]", v, -10.0, 10.0)
        for i, v in enumerate(self.rpy_deg):
            check_range(f"{path}.rpy_deg[{i}]", v, -360.0, 360.0)
        for i, v in enumerate(self.q0):
            check_range(f"{path}.q0[{i}]", v, -math.pi, math.pi)


@dataclass
class WorldConfig:
    """The physical scene: arms, box, table."""
    # The arm model, a package:// URL or a path relative to models/.
    arm_model: str = "package://drake_handover/iiwa14/iiwa14.urdf"
    # The static scenery's model directives (table, floor), a package:// URL
    # or a path relative to models/; the arms are added from arm_model.
    directives: str = "package://drake_handover/handover_scene.dmd.yaml"
    # The left arm's mount (the arm on +y).
    left_arm: ArmMount = field(default_factory=lambda: ArmMount(
        xyz=[0.0, 0.4, 0.0], q0=list(READY_POSTURE_LEFT)))
    # The right arm's mount (the arm on -y).
    right_arm: ArmMount = field(default_factory=lambda: ArmMount(
        xyz=[0.0, -0.4, 0.0], q0=list(READY_POSTURE_RIGHT)))
    # Box size [x, y, z] in metres (each in (0, 1]).
    box_size: typing.List[float] = field(default_factory=lambda: [0.3, 0.4, 0.3])
    # Box mass in kg (> 0).
    box_mass: float = 1.5
    # The pads' Coulomb friction (> 0).  Drake combines two surfaces' mu as
    # 2ab/(a+b): pad on box is 1.0 with the defaults.
    pad_friction: float = 1.0
    # The box's Coulomb friction (> 0).
    box_friction: float = 1.0
    # Coulomb friction of everything else: table, floor, arm links (> 0).
    friction: float = 0.5
    # The pads' hydroelastic modulus, Pa (> 0): compliant-hydroelastic pads.
    pad_hydroelastic_modulus: float = 2.0e6
    # The box's hydroelastic modulus, Pa (> 0): a compliant-hydroelastic box.
    box_hydroelastic_modulus: float = 1.0e7
    # Hunt-Crossley dissipation of the pads and the box, s/m (>= 0).
    hunt_crossley_dissipation: float = 10.0
    # Point-contact stiffness of the pads and the box, N/m (> 0), used
    # where contact falls back to (or is configured as) point contact.
    point_stiffness: float = 1.0e5
    # SAP's dissipation time scale of the pads and the box, s (> 0); None
    # leaves Drake's default.
    relaxation_time: typing.Optional[float] = None
    # The `world` job's hold about q0 on top of gravity compensation,
    # tau = -tau_g + M(q)(K (q0 - q) - D v): K in 1/s^2 (>= 0).
    hold_stiffness: float = 100.0
    # The `world` job's hold damping D in 1/s (>= 0).
    hold_damping: float = 20.0
    # Initial box position [x, y, z] in metres.
    box_xyz: typing.List[float] = field(default_factory=lambda: [1.6, 0.0, 1.0])
    # Place target [x, y] in metres, world frame; must lie on the table top
    # (checked when the world is built; the default table spans x in
    # [0.35, 0.95], y in [-0.5, 0.5]).
    place_target_xy: typing.List[float] = field(default_factory=lambda: [0.6, 0.0])

    def validate(self, path: str) -> None:
        self.left_arm.validate(f"{path}.left_arm")
        self.right_arm.validate(f"{path}.right_arm")
        check_length(f"{path}.box_size", self.box_size, 3)
        for i, s in enumerate(self.box_size):
            check_range(f"{path}.box_size[{i}]", s, 0.0, 1.0, lo_open=True)
        check_range(f"{path}.box_mass", self.box_mass, 0.0, lo_open=True)
        check_range(f"{path}.pad_friction", self.pad_friction, 0.0, lo_open=True)
        check_range(f"{path}.box_friction", self.box_friction, 0.0, lo_open=True)
        check_range(f"{path}.friction", self.friction, 0.0, lo_open=True)
        check_range(f"{path}.pad_hydroelastic_modulus",
                    self.pad_hydroelastic_modulus, 0.0, lo_open=True)
        check_range(f"{path}.box_hydroelastic_modulus",
                    self.box_hydroelastic_modulus, 0.0, lo_open=True)
        check_range(f"{path}.hunt_crossley_dissipation",
                    self.hunt_crossley_dissipation, 0.0)
        check_range(f"{path}.point_stiffness", self.point_stiffness, 0.0,
                    lo_open=True)
        if self.relaxation_time is not None:
            check_range(f"{path}.relaxation_time", self.relaxation_time, 0.0,
                        lo_open=True)
        check_range(f"{path}.hold_stiffness", self.hold_stiffness, 0.0)
        check_range(f"{path}.hold_damping", self.hold_damping, 0.0)
        if not self.arm_model.strip():
            raise ScenarioError(f"{path}.arm_model is empty; allowed: a "
                                "package:// URL or a path under models/")
        check_length(f"{path}.box_xyz", self.box_xyz, 3)
        check_length(f"{path}.place_target_xy", self.place_target_xy, 2)


@dataclass
class PushConfig:
    """One push on the box by the person after the hand-over (Fig. 4 d-f)."""
    # Start, seconds after the person lets go (>= 0).
    time_s: float = 1.0
    # Force [x, y, z] in newtons, world frame, applied at the box's centre of mass.
    force: typing.List[float] = field(default_factory=lambda: [10.0, 0.0, 0.0])
    # Duration of the (constant) push, seconds (> 0).
    duration_s: float = 0.2

    def validate(self, path: str) -> None:
        check_range(f"{path}.time_s", self.time_s, 0.0)
        check_length(f"{path}.force", self.force, 3)
        check_range(f"{path}.duration_s", self.duration_s, 0.0, lo_open=True)


@dataclass
class OperatorConfig:
    """The simulated person who carries the box (operator.py, hand_path.py)."""
    # Whether the person carries the box at all.
    enabled: bool = True
    # Centre of the hand-over region [x, y, z], metres (the hand path's mean end point).
    handover_xyz: typing.List[float] = field(
        default_factory=lambda: [0.6, 0.0, 0.7])
    # Half-extents [x, y, z] of the box the seeded end point is drawn in, metres (>= 0).
    handover_half_extent: typing.List[float] = field(
        default_factory=lambda: [0.04, 0.04, 0.03])
    # Wait before the hand starts moving, seconds (>= 0).
    start_delay_s: float = 0.2
    # Nominal duration of the minimum-jerk approach, seconds (> 0).
    approach_duration_s: float = 2.5
    # Seeded speed variation: the duration is scaled by 1 + U(-v, v); in [0, 0.9].
    speed_variation: float = 0.2
    # Hesitation slots along the approach (>= 0); each is active with hesitation_probability.
    hesitation_count: int = 2
    # Probability that a hesitation slot is active, in [0, 1].
    hesitation_probability: float = 0.5
    # Range [lo, hi] of a hesitation's duration, seconds (0 < lo <= hi).
    hesitation_duration_s: typing.List[float] = field(
        default_factory=lambda: [0.2, 0.6])
    # Largest fraction of the path speed a hesitation takes away, in [0, 1] (1: a stop).
    hesitation_depth: float = 0.9
    # Sway amplitude A per axis, metres (>= 0): offset A (sin(2 pi f t + phi) - sin phi), at most 2A.
    sway_amplitude: float = 0.015
    # Mean sway frequency, Hz (> 0); each axis is drawn within +-30 %.
    sway_frequency_hz: float = 0.4
    # Yaw sway amplitude of the hand, degrees (>= 0).
    sway_yaw_deg: float = 2.0
    # Translational stiffness of the hand's grip on the box, N/m (> 0).
    stiffness: float = 2000.0
    # Translational damping, N s/m (>= 0).
    damping: float = 110.0
    # Rotational stiffness, N m/rad (> 0).
    rotational_stiffness: float = 20.0
    # Rotational damping, N m s/rad (>= 0).
    rotational_damping: float = 1.5
    # The largest spring-damper force the hand can apply on top of the weight, N (> 0).
    max_force: float = 80.0
    # Let go when the hand's vertical support is below this fraction of the box's weight; in (0, 1).
    release_fraction: float = 0.3
    # ... continuously for this long, seconds (>= 0).
    release_hold_s: float = 0.15
    # After letting go, the hand withdraws this far (back along the approach), metres (>= 0).
    withdraw_distance: float = 0.3
    # Duration of the withdrawal, seconds (> 0).
    withdraw_duration_s: float = 1.0
    # Pushes on the box after the hand-over (empty: none).
    pushes: typing.List[PushConfig] = field(default_factory=list)

    def validate(self, path: str) -> None:
        check_length(f"{path}.handover_xyz", self.handover_xyz, 3)
        check_length(f"{path}.handover_half_extent",
                     self.handover_half_extent, 3)
        for i, h in enumerate(self.handover_half_extent):
            check_range(f"{path}.handover_half_extent[{i}]", h, 0.0)
        check_range(f"{path}.start_delay_s", self.start_delay_s, 0.0)
        check_range(f"{path}.approach_duration_s", self.approach_duration_s,
                    0.0, lo_open=True)
        check_range(f"{path}.speed_variation", self.speed_variation, 0.0, 0.9)
        check_range(f"{path}.hesitation_count", self.hesitation_count, 0)
        check_range(f"{path}.hesitation_probability",
                    self.hesitation_probability, 0.0, 1.0)
        check_length(f"{path}.hesitation_duration_s",
                     self.hesitation_duration_s, 2)
        check_range(f"{path}.hesitation_duration_s[0]",
                    self.hesitation_duration_s[0], 0.0, lo_open=True)
        check_range(f"{path}.hesitation_duration_s[1]",
                    self.hesitation_duration_s[1],
                    self.hesitation_duration_s[0])
        check_range(f"{path}.hesitation_depth", self.hesitation_depth,
                    0.0, 1.0)
        check_range(f"{path}.sway_amplitude", self.sway_amplitude, 0.0)
        check_range(f"{path}.sway_frequency_hz", self.sway_frequency_hz,
                    0.0, lo_open=True)
        check_range(f"{path}.sway_yaw_deg", self.sway_yaw_deg, 0.0)
        check_range(f"{path}.stiffness", self.stiffness, 0.0, lo_open=True)
        check_range(f"{path}.damping", self.damping, 0.0)
        check_range(f"{path}.rotational_stiffness", self.rotational_stiffness,
                    0.0, lo_open=True)
        check_range(f"{path}.rotational_damping", self.rotational_damping,
                    0.0)
        check_range(f"{path}.max_force", self.max_force, 0.0, lo_open=True)
        check_range(f"{path}.release_fraction", self.release_fraction,
                    0.0, 1.0, lo_open=True, hi_open=True)
        check_range(f"{path}.release_hold_s", self.release_hold_s, 0.0)
        check_range(f"{path}.withdraw_distance", self.withdraw_distance, 0.0)
        check_range(f"{path}.withdraw_duration_s", self.withdraw_duration_s,
                    0.0, lo_open=True)
        for i, push in enumerate(self.pushes):
            push.validate(f"{path}.pushes[{i}]")


@dataclass
class MocapConfig:
    """The motion-capture sensor (mocap.py) and the pads' forward kinematics
    (pad_kinematics.py)."""
    # Sampling rate in Hz (> 0); 240 in the paper.
    rate_hz: float = 240.0
    # Gaussian noise std per axis on each marker, metres (>= 0).
    noise_std: float = 0.001
    # Marker offset inside the box from each grab face, metres (>= 0); 0.17 in the paper.
    marker_offset: float = 0.17
    # Pure latency, seconds (>= 0), rounded to whole samples.
    latency_s: float = 0.0
    # Std of the measured box orientation per axis, radians (>= 0); it moves the grab points.
    orientation_noise_std: float = 0.0
    # A marker is occluded while an end-effector pad is within this distance, metres (>= 0).
    occlusion_radius: float = 0.25
    # Probability that an occluded marker's sample drops out, in [0, 1].
    occlusion_probability: float = 0.3
    # Probability that any sample is wrong (an outlier), in [0, 1].
    outlier_probability: float = 0.0
    # Extra outlier probability while occluded (Fig. 5), in [0, 1].
    occlusion_outlier_probability: float = 0.0
    # Size of a wrong sample's error, metres (>= 0), in a uniformly random direction.
    outlier_magnitude: float = 0.03
    # Std of the joint encoders' noise in the pads' forward kinematics, radians (>= 0).
    encoder_noise_std: float = 0.0

    def validate(self, path: str) -> None:
        check_range(f"{path}.rate_hz", self.rate_hz, 0.0, lo_open=True)
        check_range(f"{path}.noise_std", self.noise_std, 0.0)
        check_range(f"{path}.marker_offset", self.marker_offset, 0.0)
        check_range(f"{path}.latency_s", self.latency_s, 0.0)
        check_range(f"{path}.orientation_noise_std",
                    self.orientation_noise_std, 0.0)
        check_range(f"{path}.occlusion_radius", self.occlusion_radius, 0.0)
        for name in ("occlusion_probability", "outlier_probability",
                     "occlusion_outlier_probability"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0, 1.0)
        check_range(f"{path}.outlier_magnitude", self.outlier_magnitude, 0.0)
        check_range(f"{path}.encoder_noise_std", self.encoder_noise_std, 0.0)


@dataclass
class PlannerConfig:
    """The virtual-object planner of eqs. (14)-(16) (virtual_object.py)."""
    # Standoff of each pad from its face before contact, metres (>= 0).
    standoff: float = 0.005
    # The intercept point x_IC [x, y, z], metres; None: operator.handover_xyz.
    intercept_xyz: typing.Optional[typing.List[float]] = None
    # The coordination parameter gamma: exp (the authors'), rational, tanh, saturating or constant.
    gamma: str = "exp"
    # k of gamma = exp(-k r^2), 1/(1 + k r^2) or tanh(sqrt(k) r)/(sqrt(k) r), 1/m^2 (> 0); the authors' 0.1.
    gamma_gain: float = 0.1
    # gamma for gamma: constant, in (0, 1].
    gamma_value: float = 0.5
    # n of gamma: saturating, (1 + (k r^2)^(n/2))^(-1/n): the knee's sharpness (>= 4).
    gamma_power: float = 6.0
    # Object stiffness a1 (A1 = -a1 I of eq. 14), 1/s^2 (> 0).
    object_stiffness: float = 16.0
    # Object damping a2 (A2 = -a2 I of eq. 14), 1/s (> 0).
    object_damping: float = 8.0
    # Arm tracking stiffness a1R (A1R = -a1R I of eqs. 15-16), 1/s^2 (> 0).
    arm_stiffness: float = 100.0
    # Arm tracking damping a2R (A2R = -a2R I of eqs. 15-16), 1/s (> 0).
    arm_damping: float = 20.0
    # Coupling gain c of U_i (our reading of eq. 15; 1 = as printed; >= 0).
    coupling: float = 1.0
    # Clip on the virtual object's and the pads' reference accelerations, m/s^2 (> 0).
    max_accel: float = 20.0
    # The planner's update period, seconds (> 0); the control rate is 1 kHz.
    period_s: float = 0.001
    # Mocap filter: process noise (jerk std), m/s^3 (> 0).
    filter_jerk_std: float = 50.0
    # Mocap filter: reject samples this many sigmas off the prediction (0 disables; >= 0).
    filter_gate: float = 0.0
    # Mocap filter: decay time of the predicted acceleration in a dropout, s (> 0).
    filter_accel_decay_s: float = 0.3
    # Mocap filter: decay time of the predicted velocity in a long dropout, s (> 0).
    filter_velocity_decay_s: float = 1.0
    # Extra lateral opening of the pads while far from the object, metres (>= 0).
    opening: float = 0.08
    # Object-to-virtual-object distance at which the opening is full, metres (> 0).
    opening_distance: float = 0.15

    def validate(self, path: str) -> None:
        check_range(f"{path}.standoff", self.standoff, 0.0)
        if self.intercept_xyz is not None:
            check_length(f"{path}.intercept_xyz", self.intercept_xyz, 3)
        check_choice(f"{path}.gamma", self.gamma,
                     ("exp", "rational", "tanh", "saturating", "constant"))
        check_range(f"{path}.gamma_power", self.gamma_power, 4.0)
        check_range(f"{path}.gamma_gain", self.gamma_gain, 0.0, lo_open=True)
        check_range(f"{path}.gamma_value", self.gamma_value, 0.0, 1.0,
                    lo_open=True)
        for name in ("object_stiffness", "object_damping", "arm_stiffness",
                     "arm_damping", "max_accel", "period_s",
                     "filter_jerk_std", "filter_accel_decay_s",
                     "filter_velocity_decay_s", "opening_distance"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0,
                        lo_open=True)
        check_range(f"{path}.coupling", self.coupling, 0.0)
        check_range(f"{path}.filter_gate", self.filter_gate, 0.0)
        check_range(f"{path}.opening", self.opening, 0.0)


@dataclass
class ImpedanceConfig:
    """The joint impedance controller of eq. (18) (impedance.py)."""
    # K_d diagonal, one per joint (7 entries, shared by both arms; > 0).
    stiffness: typing.List[float] = field(
        default_factory=lambda: [400.0] * 7)
    # D_d diagonal, one per joint (7 entries; > 0).
    damping: typing.List[float] = field(default_factory=lambda: [40.0] * 7)

    def validate(self, path: str) -> None:
        check_length(f"{path}.stiffness", self.stiffness, 7)
        check_length(f"{path}.damping", self.damping, 7)
        for i, k in enumerate(self.stiffness):
            check_range(f"{path}.stiffness[{i}]", k, 0.0, lo_open=True)
        for i, d in enumerate(self.damping):
            check_range(f"{path}.damping[{i}]", d, 0.0, lo_open=True)


@dataclass
class GraspConfig:
    """The projected inverse dynamics controller of eqs. (19)-(27)."""
    # Minimum normal force per pad in the QP of eq. (27), newtons (>= 0).
    min_normal_force: float = 2.0
    # Maximum normal force per pad (do not crush the box), newtons (> min_normal_force).
    max_normal_force: float = 150.0
    # The controller's friction coefficient mu of eq. (27) (> 0); None: Drake's
    # combination 2ab/(a+b) of world.pad_friction and world.box_friction.
    friction: typing.Optional[float] = None
    # Safety factor on mu used by the QP, in (0, 1]: the QP holds the box
    # with margin * mu (1 puts the predicted wrench on the cone's surface).
    # The margin also covers unmodelled loads (a push): SAP's regularised
    # friction creeps when the shear nears the cone (0.4 let a 20 N push
    # creep 6 mm; 0.3 keeps it under 3 mm).
    friction_margin: float = 0.3
    # Torsional coefficient gamma of eq. (27), metres (>= 0): |m_z| <= gamma f_z.
    torsion_coefficient: float = 0.01
    # Centre-of-pressure limits [dx, dy] of eq. (27), metres (>= 0; at most the
    # pad's half-size 0.05): |m_y| <= dx f_z, |m_x| <= dy f_z.
    cop_limits: typing.List[float] = field(
        default_factory=lambda: [0.02, 0.02])
    # Friction cone of the QP: socp (exact cone, Clarabel) or pyramid (8 facets, OSQP).
    cone: str = "socp"
    # Weight w_m of an added cost w_m sum |m_i|^2 on the pads' predicted moments,
    # 1/(N m)^2 relative to the torque cost (>= 0; 0 is the paper's cost).
    moment_weight: float = 10.0
    # Object mass the controller assumes, kg (> 0); None: world.box_mass.
    object_mass: typing.Optional[float] = None
    # Object impedance K_d of eq. (26), translation, N/m (> 0).
    translational_stiffness: float = 1500.0
    # Object impedance D_d of eq. (26), translation, N s/m (>= 0).
    translational_damping: float = 150.0
    # Object impedance K_d of eq. (26), rotation, N m/rad (> 0).
    rotational_stiffness: float = 40.0
    # Object impedance D_d of eq. (26), rotation, N m s/rad (>= 0).  Keep it
    # small: about the grasp axis the pads alone have ~0.003 kg m^2, and a
    # 1 kHz loop is stable only for D_d * 1 ms below about that inertia.
    rotational_damping: float = 2.0
    # Null-space posture stiffness of the two elbow self-motions, N m/rad (>= 0; added).
    null_stiffness: float = 5.0
    # Null-space joint damping, N m s/rad (>= 0; added).
    null_damping: float = 3.0
    # Damping of the pads' relative (internal) translation, N s/m (>= 0; added):
    # it damps the pads' closing onto the box and vanishes in a rigid grasp.
    internal_translational_damping: float = 400.0
    # Damping of the pads' relative (internal) rotation, N m s/rad (>= 0; added).
    internal_rotational_damping: float = 0.5

    def validate(self, path: str) -> None:
        check_range(f"{path}.min_normal_force", self.min_normal_force, 0.0)
        check_range(f"{path}.max_normal_force", self.max_normal_force,
                    self.min_normal_force, lo_open=True)
        if self.friction is not None:
            check_range(f"{path}.friction", self.friction, 0.0, lo_open=True)
        check_range(f"{path}.friction_margin", self.friction_margin, 0.0, 1.0,
                    lo_open=True)
        check_range(f"{path}.torsion_coefficient", self.torsion_coefficient,
                    0.0)
        check_length(f"{path}.cop_limits", self.cop_limits, 2)
        for i, d in enumerate(self.cop_limits):
            check_range(f"{path}.cop_limits[{i}]", d, 0.0, 0.05)
        check_choice(f"{path}.cone", self.cone, ("socp", "pyramid"))
        check_range(f"{path}.moment_weight", self.moment_weight, 0.0)
        if self.object_mass is not None:
            check_range(f"{path}.object_mass", self.object_mass, 0.0,
                        lo_open=True)
        check_range(f"{path}.translational_stiffness",
                    self.translational_stiffness, 0.0, lo_open=True)
        check_range(f"{path}.translational_damping",
                    self.translational_damping, 0.0)
        check_range(f"{path}.rotational_stiffness", self.rotational_stiffness,
                    0.0, lo_open=True)
        check_range(f"{path}.rotational_damping", self.rotational_damping,
                    0.0)
        check_range(f"{path}.null_stiffness", self.null_stiffness, 0.0)
        check_range(f"{path}.null_damping", self.null_damping, 0.0)
        check_range(f"{path}.internal_translational_damping",
                    self.internal_translational_damping, 0.0)
        check_range(f"{path}.internal_rotational_damping",
                    self.internal_rotational_damping, 0.0)


@dataclass
class VisualizationConfig:
    """Meshcat options."""
    # Real-time rate when Meshcat is live (> 0).
    realtime_rate: float = 1.0
    # Publish period of the visualizer, seconds (> 0).
    publish_period_s: float = 1.0 / 32.0
    # Draw contact forces (Drake's ContactVisualizer) in Meshcat.
    show_contacts: bool = True
    # Radius of the overlay spheres (grab points, mocap, pads), metres (> 0).
    overlay_radius: float = 0.015

    def validate(self, path: str) -> None:
        check_range(f"{path}.overlay_radius", self.overlay_radius, 0.0,
                    lo_open=True)
        check_range(f"{path}.realtime_rate", self.realtime_rate, 0.0,
                    lo_open=True)
        check_range(f"{path}.publish_period_s", self.publish_period_s, 0.0,
                    lo_open=True)


@dataclass
class HoldConfig:
    """The hold job's timeline (hold.py): switch, hold, push, carry, place."""
    # t0: the switch to the contact controller is forced at this time, s (>= 0).
    switch_time_s: float = 0.3
    # After the switch the arms lift the box this much to take it from the
    # person (who lets go when they feel it), m (>= 0).
    lift_m: float = 0.02
    # The lift starts this long after the switch, s (>= 0) ...
    lift_delay_s: float = 0.2
    # ... and lasts this long, s (> 0).
    lift_duration_s: float = 0.5
    # When the arms start carrying the box to the place target, s (> switch_time_s).
    carry_start_s: float = 11.0
    # Duration of the carry to above the target (at the hold height), s (> 0).
    carry_duration_s: float = 3.0
    # Duration of the lowering onto the table, s (> 0).
    lower_duration_s: float = 2.0
    # The lowering aims this far below the box's resting height, m (>= 0): a light press.
    place_press_m: float = 0.003
    # Period of the logs (forces, poses) behind the metrics and plots, s (> 0).
    log_period_s: float = 0.005

    def validate(self, path: str) -> None:
        check_range(f"{path}.switch_time_s", self.switch_time_s, 0.0)
        check_range(f"{path}.lift_m", self.lift_m, 0.0, 0.2)
        check_range(f"{path}.lift_delay_s", self.lift_delay_s, 0.0)
        check_range(f"{path}.lift_duration_s", self.lift_duration_s, 0.0,
                    lo_open=True)
        check_range(f"{path}.carry_start_s", self.carry_start_s,
                    self.switch_time_s + self.lift_delay_s
                    + self.lift_duration_s, lo_open=True)
        check_range(f"{path}.carry_duration_s", self.carry_duration_s, 0.0,
                    lo_open=True)
        check_range(f"{path}.lower_duration_s", self.lower_duration_s, 0.0,
                    lo_open=True)
        check_range(f"{path}.place_press_m", self.place_press_m, 0.0, 0.05)
        check_range(f"{path}.log_period_s", self.log_period_s, 0.0,
                    lo_open=True)


@dataclass
class IkConfig:
    """The centralised differential IK of both arms (systems/ik.py)."""
    # QP period h, seconds (> 0); the reference is interpolated in between.
    period_s: float = 0.005
    # Pad position error gain k_p of the commanded velocity, 1/s (> 0).
    position_gain: float = 20.0
    # Pad normal alignment gain k_r, 1/s (> 0).
    rotation_gain: float = 10.0
    # Clamp on each pad's commanded linear speed, m/s (> 0).
    max_speed: float = 1.0
    # Clamp on each pad's commanded angular speed, rad/s (> 0).
    max_angular_speed: float = 3.0
    # Joint-centering gain toward the arms' q0, 1/s (>= 0).
    posture_gain: float = 1.0
    # Safety distance of the CollisionConstraint (arm-arm, arm-table), metres (> 0).
    safety_distance: float = 0.03
    # Pairs farther than this are ignored by the CollisionConstraint, metres (> safety_distance).
    influence_distance: float = 0.15
    # Joint limit margin where the velocity limit reaches 0, rad (>= 0).
    joint_min_margin: float = 0.05
    # Joint limit margin where the velocity limit is restored, rad (> joint_min_margin).
    joint_influence_margin: float = 0.25
    # Scale on the model's joint velocity limits, in (0, 1].
    velocity_limit_scale: float = 1.0
    # Feed qdd_d = (v[k] - v[k-1]) / h to the impedance controller (else 0).
    acceleration_feedforward: bool = True
    # Horizon T of the linearised collision constraint phi + dphi/dq v T >= phi_s, s (> 0).
    collision_horizon_s: float = 0.05
    # Joint-centering posture: q0 (the start) or handover (pads at standoff on a box at x_IC).
    centering_posture: str = "handover"

    def validate(self, path: str) -> None:
        for name in ("period_s", "position_gain", "rotation_gain",
                     "max_speed", "max_angular_speed", "safety_distance",
                     "collision_horizon_s"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0,
                        lo_open=True)
        check_range(f"{path}.posture_gain", self.posture_gain, 0.0)
        check_range(f"{path}.influence_distance", self.influence_distance,
                    self.safety_distance, lo_open=True)
        check_range(f"{path}.joint_min_margin", self.joint_min_margin, 0.0)
        check_range(f"{path}.joint_influence_margin",
                    self.joint_influence_margin, self.joint_min_margin,
                    lo_open=True)
        check_range(f"{path}.velocity_limit_scale", self.velocity_limit_scale,
                    0.0, 1.0, lo_open=True)
        check_choice(f"{path}.centering_posture", self.centering_posture,
                     ("q0", "handover"))


@dataclass
class HandoverConfig:
    """The hand-over job's phases (handover.py, systems/phase_supervisor.py):
    close onto the box, hold, carry, place, release, retreat."""
    # Closing starts once both pads are within this of their standoff targets, m (> 0).
    close_tolerance_m: float = 0.01
    # ... and the box (the planner's filtered estimate) moves slower than this, m/s (> 0);
    # that estimate is noisy (a swaying box: median 0.02, 99th percentile 0.12 m/s).
    close_max_speed: float = 0.15
    # ... and both pads' window-mean tangential offsets from their grab points are below this, m (> 0).
    align_tolerance_m: float = 0.0015
    # ... unless they have been near and slow this long without aligning, s (>= 0).
    align_timeout_s: float = 1.0
    # ... continuously for this long, s (>= 0).
    close_dwell_s: float = 0.1
    # Duration of the closing ramp from the standoff into the faces, s (> 0).
    close_duration_s: float = 0.5
    # The closing aims this far inside each grab face: a light squeeze, m (>= 0).
    squeeze_m: float = 0.003
    # After the switch to contact the arms lift the box this much, m (>= 0).
    lift_m: float = 0.02
    # The lift starts this long after the switch, s (>= 0) ...
    lift_delay_s: float = 0.2
    # ... and lasts this long, s (> 0).
    lift_duration_s: float = 0.5
    # The carry to the place target starts this long after the switch, s
    # (> lift_delay_s + lift_duration_s; leave time for the release and pushes).
    carry_delay_s: float = 2.0
    # Duration of the carry to above the target (at the lifted height), s (> 0).
    carry_duration_s: float = 2.5
    # Duration of the lowering onto the table, s (> 0).
    lower_duration_s: float = 1.5
    # The lowering aims this far below the box's resting height, m (>= 0).
    place_press_m: float = 0.003
    # Wait after the lowering before the commanded release, s (>= 0).
    settle_s: float = 0.3
    # On release each pad backs off this far along its normal, m (>= 0) ...
    retreat_opening_m: float = 0.1
    # ... and both rise this much, m (>= 0) ...
    retreat_lift_m: float = 0.1
    # ... over this long, s (> 0).
    retreat_duration_s: float = 1.5
    # Period of the logs behind the metrics and Fig. 5, s (> 0).
    log_period_s: float = 0.002

    def validate(self, path: str) -> None:
        for name in ("close_tolerance_m", "close_max_speed",
                     "align_tolerance_m",
                     "close_duration_s",
                     "lift_duration_s", "carry_duration_s",
                     "lower_duration_s", "retreat_duration_s",
                     "log_period_s"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0,
                        lo_open=True)
        for name in ("align_timeout_s", "close_dwell_s", "lift_delay_s",
                     "settle_s",
                     "retreat_opening_m", "retreat_lift_m"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0)
        check_range(f"{path}.squeeze_m", self.squeeze_m, 0.0, 0.02)
        check_range(f"{path}.lift_m", self.lift_m, 0.0, 0.2)
        check_range(f"{path}.place_press_m", self.place_press_m, 0.0, 0.05)
        check_range(f"{path}.carry_delay_s", self.carry_delay_s,
                    self.lift_delay_s + self.lift_duration_s, lo_open=True)


@dataclass
class MetricsConfig:
    """The ground truth behind the metrics of reach, hold and hand-over:
    one vocabulary, one set of limits (ground_truth.py)."""
    # A pad truly touches the box when its contact force (contact results) exceeds this, N (> 0).
    touch_force_n: float = 0.2
    # An entry into contact is false when either pad's true gap to its face exceeds this, m (> 0).
    false_gap_m: float = 0.01
    # Slip is measured from this long after the person lets go, s (>= 0).
    slip_reference_delay_s: float = 0.1
    # The box is dropped when it moves more than this relative to a pad while held, m (> 0).
    drop_slip_m: float = 0.03
    # The box rests on the table when its centre is within this of its resting height, m (> 0).
    rest_tolerance_m: float = 0.01
    # A placement succeeds when the box's centre ends within this of the place target (xy), m (> 0).
    place_tolerance_m: float = 0.02

    def validate(self, path: str) -> None:
        for name in ("touch_force_n", "false_gap_m", "drop_slip_m",
                     "rest_tolerance_m", "place_tolerance_m"):
            check_range(f"{path}.{name}", getattr(self, name), 0.0,
                        lo_open=True)
        check_range(f"{path}.slip_reference_delay_s",
                    self.slip_reference_delay_s, 0.0)


# ---------------------------------------------------------------------------
# The whole scenario.
# ---------------------------------------------------------------------------

SCENARIO_KINDS = ("paper_1d", "world", "reach", "hold", "handover")


def _default_plant_config() -> MultibodyPlantConfig:
    return MultibodyPlantConfig(time_step=0.001,
                                discrete_contact_approximation="sap",
                                contact_model="hydroelastic_with_fallback")


@dataclass
class Scenario:
    """Everything one run needs.  See README.md for the format."""
    # The job: paper_1d, world, reach, hold or handover.
    kind: str = "paper_1d"
    # The seed of every random draw (>= 0); `--seed` overrides it.
    seed: int = 0
    # Simulated duration in seconds (> 0).
    duration_s: float = 3.0
    # The confidence estimator's window, delta and noise model.
    confidence: ConfidenceConfig = field(default_factory=ConfidenceConfig)
    # The switching rule used by `run`.
    rule: RuleConfig = field(default_factory=RuleConfig)
    # The rules compared by `montecarlo` (empty: just `rule`).
    montecarlo_rules: typing.List[RuleConfig] = field(default_factory=list)
    # The 1-D example (kind: paper_1d).
    example_1d: Example1dConfig = field(default_factory=Example1dConfig)
    # The MultibodyPlant: SAP at 1 ms by default.
    plant: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    # Drake's SimulatorConfig, applied by the runner with ApplySimulatorConfig
    # (target_realtime_rate applies to live Meshcat runs only).
    simulator: SimulatorConfig = field(default_factory=SimulatorConfig)
    # The physical scene.
    world: WorldConfig = field(default_factory=WorldConfig)
    # The simulated person.
    operator: OperatorConfig = field(default_factory=OperatorConfig)
    # The motion capture.
    mocap: MocapConfig = field(default_factory=MocapConfig)
    # The virtual-object planner.
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    # The free-space joint impedance controller.
    impedance: ImpedanceConfig = field(default_factory=ImpedanceConfig)
    # The centralised IK of both arms.
    ik: IkConfig = field(default_factory=IkConfig)
    # The contact-phase controller.
    grasp: GraspConfig = field(default_factory=GraspConfig)
    # The hold job's timeline (kind: hold).
    hold: HoldConfig = field(default_factory=HoldConfig)
    # The hand-over job's phases (kind: handover).
    handover: HandoverConfig = field(default_factory=HandoverConfig)
    # The ground truth's limits behind the metrics (reach, hold, hand-over).
    metrics: MetricsConfig = field(default_factory=MetricsConfig)
    # Meshcat.
    visualization: VisualizationConfig = field(
        default_factory=VisualizationConfig)

    def validate(self) -> "Scenario":
        """Check every field; raise ScenarioError naming the first bad one."""
        check_choice("kind", self.kind, SCENARIO_KINDS)
        check_range("seed", self.seed, 0, 2**32 - 1)
        check_range("duration_s", self.duration_s, 0.0, lo_open=True)
        self.confidence.validate("confidence")
        self.rule.validate("rule")
        names = [r.name for r in self.montecarlo_rules]
        if len(set(names)) != len(names):
            raise ScenarioError(f"montecarlo_rules has duplicate names: {names}")
        for i, rule in enumerate(self.montecarlo_rules):
            rule.validate(f"montecarlo_rules[{i}]")
        self.example_1d.validate("example_1d")
        check_range("plant.time_step", self.plant.time_step, 0.0)
        check_choice("plant.discrete_contact_approximation",
                     self.plant.discrete_contact_approximation,
                     ("", "tamsi", "sap", "similar", "lagged"))
        check_choice("plant.contact_model", self.plant.contact_model,
                     ("point", "hydroelastic", "hydroelastic_with_fallback"))
        self.world.validate("world")
        self.operator.validate("operator")
        self.mocap.validate("mocap")
        self.planner.validate("planner")
        self.impedance.validate("impedance")
        self.ik.validate("ik")
        self.grasp.validate("grasp")
        self.hold.validate("hold")
        self.handover.validate("handover")
        self.metrics.validate("metrics")
        self.visualization.validate("visualization")
        return self


# ---------------------------------------------------------------------------
# Loading.
# ---------------------------------------------------------------------------

def _type_name(tp) -> str:
    return getattr(tp, "__name__", str(tp).replace("typing.", ""))


def _check_keys(data, schema, path: str) -> None:
    """Walk raw YAML against the dataclass schema, so that an unknown key or
    a wrong type is reported with its full dotted path (yaml_load_typed's own
    messages name only the leaf)."""
    if dataclasses.is_dataclass(schema):
        if data is None:
            return
        if not isinstance(data, dict):
            raise ScenarioError(
                f"{path or 'scenario'} must be a mapping of fields; got "
                f"{type(data).__name__}")
        hints = typing.get_type_hints(schema)
        for key, value in data.items():
            if key not in hints:
                allowed = ", ".join(sorted(hints))
                where = f"{path}.{key}" if path else str(key)
                raise ScenarioError(
                    f"{where} is not a known field; allowed: {allowed}")
            _check_keys(value, hints[key], f"{path}.{key}" if path else key)
        return
    origin = typing.get_origin(schema)
    args = typing.get_args(schema)
    if origin is typing.Union:
        if data is None and type(None) in args:
            return
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            _check_keys(data, inner[0], path)
        return
    if origin in (list, typing.List):
        if not isinstance(data, list):
            raise ScenarioError(f"{path} must be a list; got {data!r}")
        for i, item in enumerate(data):
            _check_keys(item, args[0], f"{path}[{i}]")
        return
    if schema is float:
        if isinstance(data, bool) or not isinstance(data, (int, float)):
            raise ScenarioError(f"{path} must be a number; got {data!r}")
    elif schema is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise ScenarioError(f"{path} must be an integer; got {data!r}")
    elif schema is bool:
        if not isinstance(data, bool):
            raise ScenarioError(f"{path} must be true or false; got {data!r}")
    elif schema is str:
        if not isinstance(data, str):
            raise ScenarioError(f"{path} must be a string; got {data!r}")
    # Other types (e.g. MultibodyPlantConfig) are bound C++ structs: their
    # keys are checked by yaml_load_typed itself.


def _load_one(scenario: Scenario, text: str, where: str,
              child_name: str | None = None) -> Scenario:
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0] if str(e) else "syntax error"
        raise ScenarioError(f"{where}: invalid YAML: {first}") from None
    if child_name is not None:
        if not isinstance(raw, dict) or child_name not in raw:
            names = sorted(raw) if isinstance(raw, dict) else []
            raise ScenarioError(
                f"--scenario_name {child_name!r} is not in {where}; "
                f"allowed: {', '.join(map(str, names)) or '(none)'}")
        raw = raw[child_name]
    _check_keys(raw, Scenario, "")
    try:
        if child_name is None:
            return yaml_load_typed(schema=Scenario, data=text,
                                   defaults=scenario)
        return yaml_load_typed(schema=Scenario, data=text,
                               child_name=child_name, defaults=scenario)
    except (RuntimeError, ValueError, TypeError) as e:
        msg = " ".join(str(e).split())
        raise ScenarioError(f"{where}: {msg}") from None


def load_scenario(filename: str | Path | None = None, *,
                  scenario_name: str | None = None,
                  scenario_text: str | None = None,
                  seed: int | None = None) -> Scenario:
    """Load and validate a scenario.

    `filename` is a YAML file holding one scenario, or (with
    `scenario_name`) a map of named scenarios.  `scenario_text` is YAML
    applied on top (Drake's hardware_sim idiom), and `seed` overrides the
    seed.  Raises ScenarioError (one line, naming the field) on any problem.
    """
    scenario = Scenario()
    if filename is not None:
        path = Path(filename)
        if not path.is_file():
            raise ScenarioError(f"scenario file {str(path)!r} does not exist")
        scenario = _load_one(scenario, path.read_text(), str(path),
                             scenario_name)
    elif scenario_name is not None:
        raise ScenarioError("--scenario_name needs a scenario file")
    if scenario_text:
        scenario = _load_one(scenario, scenario_text, "--scenario_text")
    if seed is not None:
        scenario.seed = seed
    return scenario.validate()


def scenario_to_yaml(scenario: Scenario) -> str:
    """The scenario as YAML text (for writing beside a run's results)."""
    from pydrake.common.yaml import yaml_dump_typed
    return yaml_dump_typed(scenario)

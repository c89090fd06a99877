"""Scenario sections of the physical scene: the arms' mounts, the box and
the table (chains/station.py), and the simulated person with their pushes
(operator.py, hand_path.py).  Each field's doc comment states what its
`spec` allows (fields.py checks it).  Layer: bottom.
"""

import math
import typing
from dataclasses import dataclass

from drake_handover.errors import check_range
from drake_handover.scenario.fields import spec

# A "ready" posture: upper arm nearly vertical, forearm forward, the pad
# 0.6 m in front of the base at 0.64 m height, its normal along +x; the
# left arm turned 0.35 rad outward (+y), the right arm mirrored, so that the
# person can bring the 0.4 m box in between without touching them.
READY_POSTURE = (0.0, 0.2, 0.0, -1.7, 0.0, -0.33, 0.0)
READY_POSTURE_LEFT = (0.35,) + READY_POSTURE[1:]
READY_POSTURE_RIGHT = (-0.35,) + READY_POSTURE[1:]

PUSH_DIRECTIONS = ("fixed", "random")
HAND_FACES = ("+x", "-x", "+y", "-y", "+z", "-z")


@dataclass
class ArmMount:
    """Where one arm's base is welded, in the world frame."""
    # Base position [x, y, z] in metres, each in [-10, 10].
    xyz: typing.List[float] = spec([0.0, 0.0, 0.0], length=3, ge=-10, le=10)
    # Base orientation [roll, pitch, yaw] in degrees, each in [-360, 360].
    rpy_deg: typing.List[float] = spec([0.0, 0.0, 0.0], length=3,
                                       ge=-360, le=360)
    # Initial (and held) joint positions q1..q7 in radians, each in
    # [-3.14159, 3.14159] (+-pi) and within the model's joint limits
    # (checked when the world is built).
    q0: typing.List[float] = spec(list(READY_POSTURE), length=7,
                                  ge=-math.pi, le=math.pi)


#: The heaviest box: two iiwa14-class arms, each rated for 14 kg at its
#: flange.  A heavier box cannot be carried whatever the controllers do.
MAX_BOX_MASS_KG = 28.0
_BOX_MASS_WHY = ("the two iiwa14-class arms carry 14 kg each at their "
                 "rated payload; a mass in grams?")


@dataclass
class WorldConfig:
    """The physical scene: arms, box, table."""
    # The arm model, a package:// URL or a path relative to models/.
    arm_model: str = spec("package://drake_handover/iiwa14/iiwa14.urdf",
                          nonempty="a package:// URL or a path under models/")
    # The static scenery's model directives (table, floor), a package:// URL
    # or a path relative to models/; the arms are added from arm_model.
    directives: str = "package://drake_handover/handover_scene.dmd.yaml"
    # The left arm's mount (the arm on +y).
    left_arm: ArmMount = spec(factory=lambda: ArmMount(
        xyz=[0.1, 0.4, 0.0], q0=list(READY_POSTURE_LEFT)))
    # The right arm's mount (the arm on -y).
    right_arm: ArmMount = spec(factory=lambda: ArmMount(
        xyz=[0.1, -0.4, 0.0], q0=list(READY_POSTURE_RIGHT)))
    # Box size [x, y, z] in metres (each in (0, 1]).
    box_size: typing.List[float] = spec([0.3, 0.4, 0.3], length=3, gt=0,
                                        le=1, unit="m")
    # Box mass in kg (> 0; at most 28: what the two arms can carry).
    box_mass: float = spec(1.5, gt=0, cap=MAX_BOX_MASS_KG, unit="kg",
                           why=_BOX_MASS_WHY)
    # The pads' Coulomb friction (> 0).  Drake combines two surfaces' mu as
    # 2ab/(a+b): pad on box is 1.0 with the defaults.
    pad_friction: float = spec(1.0, gt=0)
    # The box's Coulomb friction (> 0).
    box_friction: float = spec(1.0, gt=0)
    # Coulomb friction of everything else: table, floor, arm links (> 0).
    friction: float = spec(0.5, gt=0)
    # The pads' hydroelastic modulus, Pa (> 0): compliant-hydroelastic pads.
    pad_hydroelastic_modulus: float = spec(2.0e6, gt=0)
    # The box's hydroelastic modulus, Pa (> 0): a compliant-hydroelastic box.
    box_hydroelastic_modulus: float = spec(1.0e7, gt=0)
    # The pads' hydroelastic model: compliant (pad_hydroelastic_modulus; pad and
    # box meet as two compliant volumes) or rigid (the box's compliance alone;
    # the plant's step in contact takes about 23 % fewer instructions).
    pad_hydroelastic: str = spec("compliant", choices=("compliant", "rigid"))
    # Hunt-Crossley dissipation of the pads and the box, s/m (>= 0).
    hunt_crossley_dissipation: float = spec(10.0, ge=0)
    # Point-contact stiffness of the pads and the box, N/m (> 0), used
    # where contact falls back to (or is configured as) point contact.
    point_stiffness: float = spec(1.0e5, gt=0)
    # SAP's dissipation time scale of the pads and the box, s (> 0); None
    # leaves Drake's default.
    relaxation_time: typing.Optional[float] = spec(None, gt=0)
    # The `world` job's hold about q0 on top of gravity compensation,
    # tau = -tau_g + M(q)(K (q0 - q) - D v): K in 1/s^2 (>= 0).
    hold_stiffness: float = spec(100.0, ge=0)
    # The `world` job's hold damping D in 1/s (>= 0).
    hold_damping: float = spec(20.0, ge=0)
    # Initial box position [x, y, z] in metres.
    box_xyz: typing.List[float] = spec([1.6, 0.0, 1.0], length=3)
    # Place target [x, y] in metres, world frame; must lie on the table top
    # (checked when the world is built; the default table spans x in
    # [0.35, 0.95], y in [-0.5, 0.5]).
    place_target_xy: typing.List[float] = spec([0.68, 0.0], length=2)


@dataclass
class PushConfig:
    """One push on the box by the person after the hand-over (Fig. 4 d-f)."""
    # Start, seconds after the person lets go (>= 0).
    time_s: float = spec(1.0, ge=0)
    # Force [x, y, z] in newtons, world frame, applied at the box's centre of mass.
    force: typing.List[float] = spec([10.0, 0.0, 0.0], length=3)
    # Duration of the (constant) push, seconds (> 0).
    duration_s: float = spec(0.2, gt=0)
    # fixed: `force` as given; random: |force| newtons horizontally, at an
    # azimuth drawn uniformly in [0, 2 pi) from the run's seed (the
    # person's draws), so any horizontal direction, the pads' normals too.
    direction: str = spec("fixed", choices=PUSH_DIRECTIONS)


@dataclass
class OperatorConfig:
    """The simulated person who carries the box (operator.py, hand_path.py)."""
    # Whether the person carries the box at all.
    enabled: bool = True
    # Centre of the hand-over region [x, y, z], metres (the hand path's mean end point).
    handover_xyz: typing.List[float] = spec([0.6, 0.0, 0.7], length=3)
    # Half-extents [x, y, z] of the box the seeded end point is drawn in, metres (>= 0).
    handover_half_extent: typing.List[float] = spec([0.04, 0.04, 0.03],
                                                    length=3, ge=0)
    # The box's yaw about world z at the hand-over, turned over the approach, degrees (in [-90, 90]).
    handover_yaw_deg: float = spec(0.0, ge=-90, le=90)
    # Wait before the hand starts moving, seconds (>= 0).
    start_delay_s: float = spec(0.2, ge=0)
    # Nominal duration of the minimum-jerk approach, seconds (> 0).
    approach_duration_s: float = spec(2.5, gt=0)
    # Seeded speed variation: the duration is scaled by 1 + U(-v, v); in [0, 0.9].
    speed_variation: float = spec(0.2, ge=0, le=0.9)
    # Hesitation slots along the approach (>= 0; at most 1000); each is
    # active with hesitation_probability.
    hesitation_count: int = spec(2, ge=0, cap=1000,
                                 why="each slot is drawn and timed per run")
    # Probability that a hesitation slot is active, in [0, 1].
    hesitation_probability: float = spec(0.5, ge=0, le=1)
    # Range [lo, hi] of a hesitation's duration, seconds (each > 0; lo <= hi).
    hesitation_duration_s: typing.List[float] = spec([0.2, 0.6], length=2,
                                                     gt=0)
    # Largest fraction of the path speed a hesitation takes away, in [0, 1] (1: a stop).
    hesitation_depth: float = spec(0.9, ge=0, le=1)
    # Sway amplitude A per axis, metres (>= 0): offset A (sin(2 pi f t + phi) - sin phi), at most 2A.
    sway_amplitude: float = spec(0.015, ge=0)
    # Mean sway frequency, Hz (> 0); each axis is drawn within +-30 %.
    sway_frequency_hz: float = spec(0.4, gt=0)
    # Yaw sway amplitude of the hand, degrees (>= 0).
    sway_yaw_deg: float = spec(2.0, ge=0)
    # Translational stiffness of the hand's grip on the box, N/m (> 0).
    stiffness: float = spec(2000.0, gt=0)
    # Translational damping, N s/m (>= 0).
    damping: float = spec(110.0, ge=0)
    # Rotational stiffness, N m/rad (> 0).
    rotational_stiffness: float = spec(20.0, gt=0)
    # Rotational damping, N m s/rad (>= 0).
    rotational_damping: float = spec(1.5, ge=0)
    # The largest spring-damper force the hand can apply on top of the weight, N (> 0).
    max_force: float = spec(80.0, gt=0)
    # Let go when the hand's vertical support is below this fraction of the box's weight; in (0, 1).
    release_fraction: float = spec(0.3, gt=0, lt=1)
    # ... continuously for this long, seconds (>= 0).
    release_hold_s: float = spec(0.15, ge=0)
    # After letting go, the hand withdraws this far (back along the approach), metres (>= 0).
    withdraw_distance: float = spec(0.3, ge=0)
    # Duration of the withdrawal, seconds (> 0).
    withdraw_duration_s: float = spec(1.0, gt=0)
    # The box face (in the box's frame) the person's two palms hold: +x, -x, +y, -y, +z or -z (the pads grab +-y; -z: palms up under the bottom, wrists at the person's +x edge).
    hand_face: str = spec("-z", choices=HAND_FACES)
    # Each hand's size [length (fingers), width, thickness], metres (each > 0).
    hand_size: typing.List[float] = spec([0.18, 0.09, 0.03], length=3, gt=0)
    # Centre-to-centre distance of the two hands across the face, metres (>= 0).
    hand_spacing_m: float = spec(0.2, ge=0)
    # The hands follow the box (then withdraw) sampled this often, s (> 0); the robots' clearance to them is measured at the same instants.
    hand_period_s: float = spec(0.01, gt=0)
    # Pushes on the box after the hand-over (empty: none; at most 100).
    pushes: typing.List[PushConfig] = spec(
        [], max_length=100, why="each push is a scheduled force event")

    def constraints(self, path: str) -> None:
        lo, hi = self.hesitation_duration_s
        check_range(f"{path}.hesitation_duration_s[1]", hi, lo)

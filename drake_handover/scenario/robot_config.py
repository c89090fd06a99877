"""Scenario section `robot:`: the truth of the simulated arms, as against the
controllers' model.

The controllers, observers and estimators use the nominal arm model
(world.arm_model) and read only what a real robot gives them; this section
says how the simulated arms and their sensors and drives differ from that
(chains/robot.py builds it; docs/robot.md).  Every field 0 (and
velocity_estimate.method: exact) is the ideal robot of the earlier rounds.
Each field's doc comment states what its `spec` allows (fields.py checks
it).  Layer: bottom.
"""

import math
import typing
from dataclasses import dataclass

from drake_handover.errors import fail
from drake_handover.scenario.fields import spec

VELOCITY_ESTIMATES = ("exact", "filtered_difference")

#: The period of the arms' control loop (the controllers' 1 kHz, FRI's), s:
#: the actuation delay is a whole number of these.
CONTROL_PERIOD_S = 0.001


@dataclass
class VelocityEstimateConfig:
    """How the controllers get the joint velocities from the encoders."""
    # exact (the simulator's v: the ideal robot only) or filtered_difference
    # ((q_k - q_{k-1}) / h through a first-order low-pass at cutoff_hz).
    method: str = spec("exact", choices=VELOCITY_ESTIMATES)
    # The low-pass's cut-off frequency, Hz (in (0, 500]: below the 1 kHz
    # loop's Nyquist frequency).
    cutoff_hz: float = spec(100.0, gt=0, le=500)


@dataclass
class RobotConfig:
    """The simulated arms' truth: link parameters, joint friction, encoders,
    drives.  All zero: the ideal robot."""
    # Relative std of each link's mass (links 1-7 of both arms, drawn from the seed), in [0, 0.3].
    link_mass_error: float = spec(0.0, ge=0, le=0.3)
    # Std of each link's centre-of-mass offset per axis (drawn from the seed), metres (in [0, 0.05]).
    link_com_error_m: float = spec(0.0, ge=0, le=0.05)
    # Coulomb friction per joint (7, both arms), N m (>= 0); the controllers do not model it.
    coulomb_friction: typing.List[float] = spec([0.0] * 7, length=7, ge=0)
    # Viscous friction per joint (7, both arms) beyond the model's joint damping, N m s/rad (>= 0).
    viscous_friction: typing.List[float] = spec([0.0] * 7, length=7, ge=0)
    # Std of the joint encoders' noise on every position a controller or estimator reads, radians (>= 0).
    encoder_noise_std: float = spec(0.0, ge=0)
    # The encoders' quantization step, radians (>= 0; 0: none).
    encoder_resolution: float = spec(0.0, ge=0)
    # How the controllers get the joint velocities from the encoder positions.
    velocity_estimate: VelocityEstimateConfig = spec(
        factory=VelocityEstimateConfig)
    # Delay from a commanded torque to the joints, seconds (in [0, 0.05]; whole 1 ms control periods).
    actuation_delay_s: float = spec(0.0, ge=0, le=0.05)
    # Std of a white torque noise at the joints, drawn every control period, N m (>= 0).
    torque_noise_std: float = spec(0.0, ge=0)

    def constraints(self, path: str) -> None:
        steps = self.actuation_delay_s / CONTROL_PERIOD_S
        if abs(steps - round(steps)) > 1e-6:
            fail(f"{path}.actuation_delay_s", self.actuation_delay_s,
                 "0 or whole control periods of "
                 f"{CONTROL_PERIOD_S:g} s (e.g. 0.001, 0.002), seconds")

    def delay_steps(self) -> int:
        """The actuation delay in control periods."""
        return int(round(self.actuation_delay_s / CONTROL_PERIOD_S))

    def is_ideal(self) -> bool:
        """True when the simulated arms are the controllers' model, read
        exactly (the earlier rounds' robot)."""
        return (self.link_mass_error == 0 and self.link_com_error_m == 0
                and not any(self.coulomb_friction)
                and not any(self.viscous_friction)
                and self.encoder_noise_std == 0
                and self.encoder_resolution == 0
                and self.velocity_estimate.method == "exact"
                and self.delay_steps() == 0 and self.torque_noise_std == 0)

    def encoder_position_std(self) -> float:
        """The encoders' position error std, radians: the noise and the
        quantization's step / sqrt(12), independent."""
        return math.hypot(self.encoder_noise_std,
                          self.encoder_resolution / math.sqrt(12.0))


@dataclass
class FrictionCompensationConfig:
    """The controllers' own model of the joints' friction, compensated on
    every commanded torque (chains/robot.py): an identified model, not the
    simulated truth (robot.coulomb_friction, robot.viscous_friction)."""
    # Coulomb friction the controllers compensate per joint (7, both arms), N m (>= 0).
    coulomb: typing.List[float] = spec([0.0] * 7, length=7, ge=0)
    # Viscous friction the controllers compensate per joint (7), N m s/rad (>= 0).
    viscous: typing.List[float] = spec([0.0] * 7, length=7, ge=0)
    # The compensation's tanh(v / this) on the estimated velocity, rad/s (> 0): wider than the velocity estimate's noise.
    smoothing_velocity: float = spec(0.1, gt=0)

    def is_off(self) -> bool:
        return not any(self.coulomb) and not any(self.viscous)

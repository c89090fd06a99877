"""The contact controller's parameters (`ControllerParams`) and their one
translation from the scenario (`controller_params`, from its grasp: and
world: sections), with the two rules the other blocks share: the friction
the controllers assume (`contact_friction`) and the box mass they assume
(`assumed_object_mass`).

Layer: numerics (the scenario's sections read by name; no Drake).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from drake_handover.control import grasp_qp
from drake_handover.control.contact_law import box_inertia


@dataclass
class ControllerParams:
    """The numbers of the contact controller, made by `controller_params`
    from the scenario's grasp and world sections (each field named as a
    GraspConfig field is that field; see it for the meaning and unit)."""
    # Object mass the controller assumes, kg (`assumed_object_mass`).
    object_mass: float
    # Object rotational inertia about its centre (3 x 3, object axes).
    object_inertia: np.ndarray
    # One grasp_qp.PadLimits per pad (left, right).
    pad_limits: list
    # grasp.cone: "socp" (Clarabel) or "pyramid" (OSQP).
    cone: str
    # Object impedance K_d of eq. (26): [rotation (N m/rad) x3, position (N/m) x3].
    stiffness: np.ndarray
    # Object impedance D_d of eq. (26): [N m s/rad x3, N s/m x3].
    damping: np.ndarray
    # Null-space posture stiffness (N m/rad) and damping (N m s/rad) (added).
    null_stiffness: float
    null_damping: float
    # Damping of the pads' relative motion (added): N s/m, N m s/rad.
    internal_translational_damping: float
    internal_rotational_damping: float
    # Weight of the added pad-moment cost in the QP (0: the paper's cost).
    moment_weight: float
    # Period of the QP of eq. (27), s (>= period; u1c held in between).
    qp_period_s: float
    # Grip-load coupling (grip_load.py): the observer bandwidth K of its
    # eq. (1), 1/s, and the ramp-down time of its eq. (4), s.
    load_observer_gain: float
    load_ramp_down_s: float
    # Controller period, s.
    period: float = 0.001
    # Activation time, s.
    start_time: float = 0.0
    # The load case's PadLimits per pad (None: no grip-load coupling).
    load_limits: list | None = None
    # The squeeze for an unknown friction (None: off): every pad's f_min is
    # at least m g / (2 friction_floor), m the object mass in use (the
    # measured one with mass_input), capped at floor_cap x f_max; N/N.
    friction_floor: float | None = None
    floor_cap: float = 0.9


def contact_friction(grasp_config, world_config) -> float:
    """The pad-box friction coefficient the controllers assume:
    grasp.friction, else Drake's combination 2ab/(a+b) of
    world.pad_friction and world.box_friction."""
    if grasp_config.friction is not None:
        return grasp_config.friction
    a, b = world_config.pad_friction, world_config.box_friction
    return 2 * a * b / (a + b)


def assumed_object_mass(grasp_config, world_config) -> float:
    """The box mass the controllers assume, kg: grasp.object_mass, else
    world.box_mass (the true one)."""
    return (world_config.box_mass if grasp_config.object_mass is None
            else grasp_config.object_mass)


def controller_params(grasp_config, world_config, period: float = 0.001,
                      start_time: float = 0.0) -> ControllerParams:
    """ControllerParams from the scenario's `grasp` and `world` sections:
    every field named as one of GraspConfig's is that field; the mass
    (`assumed_object_mass`), the box's inertia, the pads' limits (the
    friction of `contact_friction` times grasp.friction_margin), the
    impedance's K_d and D_d and the friction floor are derived here."""
    g = grasp_config
    mu = contact_friction(g, world_config)
    lim = grasp_qp.PadLimits(mu=g.friction_margin * mu,
                          gamma=g.torsion_coefficient,
                          dx=g.cop_limits[0], dy=g.cop_limits[1],
                          f_min=g.min_normal_force, f_max=g.max_normal_force)
    # An unknown friction (grasp.friction_floor): the load case's torsion
    # limit is the floor's (torsional friction scales with mu; soft, so it
    # raises the squeeze instead of failing a solve).
    gamma_load = (g.torsion_coefficient if g.friction_floor is None else
                  g.torsion_coefficient * min(1.0, g.friction_floor / mu))
    load = (None if not g.grip_load_coupling else
            [dataclasses.replace(lim, mu=g.load_friction_margin * mu,
                                 gamma=gamma_load)] * 2)
    mass = assumed_object_mass(g, world_config)
    given = dict(
        object_mass=mass,
        object_inertia=box_inertia(mass, world_config.box_size),
        pad_limits=[lim, lim],
        stiffness=np.array([g.rotational_stiffness] * 3
                           + [g.translational_stiffness] * 3),
        damping=np.array([g.rotational_damping] * 3
                         + [g.translational_damping] * 3),
        period=period, start_time=start_time, load_limits=load,
        friction_floor=(None if g.friction_floor is None
                        else g.friction_margin * g.friction_floor))
    named = {f.name: getattr(g, f.name)
             for f in dataclasses.fields(ControllerParams)
             if f.name not in given and hasattr(g, f.name)}
    return ControllerParams(**given, **named)

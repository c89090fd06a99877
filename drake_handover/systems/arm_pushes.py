"""`ArmPushes`: the person bumping the arms (`world.arm_pushes`).

Each entry is a constant force `force` (N, world frame) on one arm's link
`link` (iiwa_link_1 .. iiwa_link_7), applied at that link's origin, over
[time_s, time_s + duration_s) of simulated time.  What it is for: a force
on an arm that is not the box on a pad, so that the proprioceptive contact
evidence (systems/contact_observer.py) can be tested against it.

Ports
  outputs  applied_force: a list of ExternallyAppliedSpatialForce (the
           pushes acting now; empty otherwise), for the world plant's
           applied spatial force input (merged with the person's by an
           ExternallyAppliedSpatialForceMultiplexer, `add_arm_pushes`).

No state, no randomness: the output depends on the time only.

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import (ExternallyAppliedSpatialForce,
                                     ExternallyAppliedSpatialForceMultiplexer)
from pydrake.systems.framework import LeafSystem


def active_pushes(pushes, t: float) -> list:
    """The indices of the pushes acting at time t ([start, end))."""
    return [i for i, p in enumerate(pushes)
            if p.time_s <= t < p.time_s + p.duration_s]


class ArmPushes(LeafSystem):
    """See the module doc.  `plant`: the world plant (finalized); `pushes`:
    the ArmPushConfig list; `arms`: {"left": ModelInstanceIndex, "right":
    ...} of the arms in `plant`."""

    def __init__(self, plant, pushes, arms: dict):
        super().__init__()
        self._pushes = tuple(pushes)
        self._forces = []
        for p in self._pushes:
            body = plant.GetBodyByName(p.link, arms[p.arm])
            f = ExternallyAppliedSpatialForce()
            f.body_index = body.index()
            f.p_BoBq_B = np.zeros(3)
            f.F_Bq_W = SpatialForce(np.zeros(3), np.asarray(p.force, float))
            self._forces.append(f)
        self.DeclareAbstractOutputPort(
            "applied_force",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc, prerequisites_of_calc={self.time_ticket()})

    def _calc(self, context, output):
        t = context.get_time()
        output.set_value([self._forces[i]
                          for i in active_pushes(self._pushes, t)])


def add_arm_pushes(builder, plant, pushes, arms: dict, person_force=None,
                   connect: bool = True):
    """Add `ArmPushes`; with `connect`, drive the plant's applied spatial
    force input with it, merged with `person_force` (the person's
    applied_force output, or None: the pushes alone).  Returns the
    ArmPushes."""
    pusher = builder.AddNamedSystem("arm_pushes",
                                    ArmPushes(plant, pushes, arms))
    if not connect:
        return pusher
    if person_force is None:
        builder.Connect(pusher.get_output_port(),
                        plant.get_applied_spatial_force_input_port())
        return pusher
    merge = builder.AddNamedSystem("applied_forces",
                                   ExternallyAppliedSpatialForceMultiplexer(2))
    builder.Connect(person_force, merge.get_input_port(0))
    builder.Connect(pusher.get_output_port(), merge.get_input_port(1))
    builder.Connect(merge.get_output_port(),
                    plant.get_applied_spatial_force_input_port())
    return pusher

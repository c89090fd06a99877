"""`GravityRegressor`: the arms' gravity torque as a linear map of their
links' parameters, on the controllers' model (observer_bias.py eq. (2)).

  regressor(q)   Y (n x 4 L): r_bias = Y(q) dpi for dpi = (dm_i, dh_i) per
                 link (L = 7 per arm, scene.arm_truth.LINKS, both arms)
  covariance(mass_error, com_error_m)
                 Sigma (4 L x 4 L) of dpi for the robot's stated errors
                 (observer_bias.parameter_covariance on the model's masses
                 and centres of mass)

Not a LeafSystem: a numerics helper the systems hold (its own context of
the plant; no ports, no state).

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.tree import JacobianWrtVariable

from drake_handover.control import observer_bias
from drake_handover.scene.arm_truth import LINKS


class GravityRegressor:
    """See the module doc.  `arms`: scene.plant.ArmsPlant (the controllers'
    model)."""

    def __init__(self, arms):
        self._plant = plant = arms.plant
        self._ctx = plant.CreateDefaultContext()
        self._bodies = [plant.GetBodyByName(name, inst)
                        for inst in arms.instances for name in LINKS]
        self._gravity = np.asarray(
            plant.gravity_field().gravity_vector(), dtype=float)

    @property
    def num_links(self) -> int:
        return len(self._bodies)

    def regressor(self, q) -> np.ndarray:
        plant, ctx = self._plant, self._ctx
        plant.SetPositions(ctx, np.asarray(q, dtype=float))
        world = plant.world_frame()
        jacobians, rotations = [], []
        for body in self._bodies:
            frame = body.body_frame()
            jacobians.append(plant.CalcJacobianSpatialVelocity(
                ctx, JacobianWrtVariable.kV, frame, np.zeros(3), world,
                world))
            rotations.append(body.EvalPoseInWorld(ctx).rotation().matrix())
        return observer_bias.gravity_regressor(jacobians, rotations,
                                               self._gravity)

    def covariance(self, mass_error: float, com_error_m: float) -> np.ndarray:
        masses = [b.default_mass() for b in self._bodies]
        coms = [b.default_com() for b in self._bodies]
        return observer_bias.parameter_covariance(masses, coms, mass_error,
                                                  com_error_m)

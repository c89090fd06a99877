"""Gravity compensation plus a joint PD: holds the arms at a posture.

    tau = -tau_g(q) + M(q) (K_p (q_0 - q) - K_d v)

tau_g(q) is the gravity generalized force and M(q) the mass matrix of the
controller's OWN model of the arms (its own context of `ArmsPlant.plant`,
never the simulated plant's), so with K_p = K_d = 0 this is pure gravity
compensation: an exact model holds any posture at rest.  The PD is scaled by
M(q) (gains in 1/s^2 and 1/s, as in eq. (18)) because a plain joint PD is
evaluated explicitly once per 1 ms step: with the light wrist links
(~1e-3 kg m^2) any useful joint damping in N m s/rad would exceed the
explicit stability limit (K_d dt / I < 2) and the wrist would blow up.  This is the `world` job's stand-in for a controller;
the paper's free-space controller is eq. (18) (`systems/impedance.py`).

Layer: systems.  A thin wrapper; no diagram import.
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import BasicVector, LeafSystem


class GravityHold(LeafSystem):
    """Joint PD about a fixed posture, plus gravity compensation.

    Ports (n = plant.num_velocities() == plant.num_actuated_dofs()):
      input  estimated_state (2n)  [q, v] measured
      output actuation       (n)   clip(tau, -limit, limit)

    Args:
      plant: a finalized MultibodyPlant with nq == nv == nu (the
        controller's model, e.g. `world.make_arms_plant(scenario).plant`).
      q0: the held posture (n).
      kp: joint stiffness, 1/s^2 (scalar or n entries, >= 0): omega_n^2.
      kd: joint damping, 1/s (scalar or n entries, >= 0): 2 zeta omega_n.
    """

    def __init__(self, plant: MultibodyPlant, q0, kp=0.0, kd=0.0):
        super().__init__()
        n = plant.num_velocities()
        if plant.num_positions() != n or plant.num_actuated_dofs() != n:
            raise ValueError("GravityHold needs nq == nv == nu; got "
                             f"{plant.num_positions()}, {n}, "
                             f"{plant.num_actuated_dofs()}")
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._n = n
        self._q0 = np.asarray(q0, dtype=float).reshape(n)
        self._kp = np.broadcast_to(np.asarray(kp, dtype=float), (n,)).copy()
        self._kd = np.broadcast_to(np.asarray(kd, dtype=float), (n,)).copy()
        if np.any(self._kp < 0) or np.any(self._kd < 0):
            raise ValueError("GravityHold gains must be >= 0")
        self._pd = bool(np.any(self._kp > 0) or np.any(self._kd > 0))
        limits = np.full(n, np.inf)
        for index in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(index)
            limits[actuator.input_start()] = actuator.effort_limit()
        self._limits = limits
        # B maps actuation to generalized forces; for the arms B = I, but the
        # actuator order need not equal the velocity order in general.
        self._B_inv = np.linalg.inv(plant.MakeActuationMatrix())
        self.DeclareVectorInputPort("estimated_state", 2 * n)
        self.DeclareVectorOutputPort("actuation", BasicVector(n),
                                     self._calc_actuation)

    def _calc_actuation(self, context, output):
        x = self.get_input_port(0).Eval(context)
        q, v = x[:self._n], x[self._n:]
        self._plant.SetPositions(self._context, q)
        tau_g = self._plant.CalcGravityGeneralizedForces(self._context)
        tau = -tau_g
        if self._pd:
            self._plant.SetVelocities(self._context, v)
            M = self._plant.CalcMassMatrix(self._context)
            tau = tau + M @ (self._kp * (self._q0 - q) - self._kd * v)
        u = np.clip(self._B_inv @ tau, -self._limits, self._limits)
        output.SetFromVector(u)

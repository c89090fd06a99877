"""The free-space joint impedance controller of eq. (18).

    tau = M(q) (qdd_d - D_d (qd - qd_d) - K_d (q - q_d)) + H(q, qd)        (18)

M is the mass matrix and H(q, qd) = C(q, qd) qd - tau_g(q) the Coriolis,
centrifugal and gravity terms, both of the controller's OWN model of the
robot (its own plant context, never the simulated plant's).  As printed,
M(q) multiplies the whole PD term, so K_d and D_d are in acceleration units
(1/s^2 and 1/s): the same law, gain for gain, as Drake's
`InverseDynamicsController` (ki = 0), which is this controller's test oracle.
We evaluate (18) as one recursive Newton-Euler pass,
`MultibodyPlant.CalcInverseDynamics(ctx, vd_cmd, forces)` with the force
elements' contribution (gravity) as the applied forces, which is exactly
M vd_cmd + C qd - tau_g without forming M.

Departures from the printed text: none in the law.  Added: the torques are
clipped to each actuator's effort limit, and the controller says how many
were clipped (output `saturated`), because a real iiwa's drive clips too and
a silent clip would hide a bad reference.

Layer: systems.  A thin wrapper; no diagram import.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer


def _per_dof(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise ValueError(f"{name} has {arr.size} entries; expected 1 or {n}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be finite and >= 0; got {arr}")
    return arr


def plant_effort_limits(plant: MultibodyPlant) -> np.ndarray:
    """Each actuator's effort limit in actuation order (inf where unset)."""
    limits = np.full(plant.num_actuated_dofs(), np.inf)
    for index in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(index)
        limits[actuator.input_start()] = actuator.effort_limit()
    return limits


class JointImpedanceController(LeafSystem):
    """Joint impedance control, eq. (18), with torque saturation.

    Ports (n = plant.num_velocities(), nu = plant.num_actuated_dofs()):
      inputs
        estimated_state       (2n)  [q, qd] measured
        desired_state         (2n)  [q_d, qd_d]
        desired_acceleration  (n)   qdd_d (must be connected: use a
                                    ConstantVectorSource of zeros when there
                                    is no reference acceleration)
      outputs
        actuation             (nu)  clip(B^T tau, -limit, limit)
        saturated             (1)   how many actuators were clipped (0..nu)

    For the dual-arm world, `plant` is `world.make_arms_plant(scenario).plant`
    and the state is [q_left, q_right, v_left, v_right], the actuation
    [tau_left, tau_right].  The law is direct feedthrough and stateless: it
    is evaluated whenever the (discrete, 1 kHz) simulated plant steps.

    Args:
      plant: a finalized MultibodyPlant with nq == nv (the controller's model).
      stiffness: K_d diagonal, 1/s^2: a scalar or n entries.
      damping: D_d diagonal, 1/s: a scalar or n entries.
      effort_limits: nu clip limits (N m); None takes the plant actuators'
        effort limits (inf where unset).
      plant_context: optional context whose parameters the controller copies
        (as InverseDynamicsController does).
    """

    def __init__(self, plant: MultibodyPlant, stiffness, damping,
                 effort_limits=None, plant_context=None):
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("JointImpedanceController: the plant must be "
                             "finalized")
        n = plant.num_velocities()
        if plant.num_positions() != n:
            raise ValueError("JointImpedanceController needs nq == nv; got "
                             f"nq={plant.num_positions()}, nv={n}")
        self._plant = plant
        self._n = n
        self._nu = plant.num_actuated_dofs()
        self._kp = _per_dof("stiffness", stiffness, n)
        self._kd = _per_dof("damping", damping, n)
        if effort_limits is None:
            self._limits = plant_effort_limits(plant)
        else:
            self._limits = _per_dof("effort_limits", effort_limits, self._nu)
        # B maps actuation to generalized forces; the controller outputs
        # u = B^T tau (exact for a fully actuated plant with B a permutation).
        self._B_T = plant.MakeActuationMatrix().T
        # B = I (the usual fully actuated case): u = tau, no product.
        self._B_identity = bool(self._B_T.shape == (n, n) and np.array_equal(
            self._B_T, np.eye(n)))
        self._neg_limits = -self._limits
        self._context = plant.CreateDefaultContext()
        if plant_context is not None:
            self._context.SetTimeStateAndParametersFrom(plant_context)
        self._forces = MultibodyForces(plant)

        self._x_in = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._xd_in = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._a_in = self.DeclareVectorInputPort("desired_acceleration", n)
        self._torque_cache = self.DeclareCacheEntry(
            description="impedance torques (unsaturated)",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(np.zeros(self._nu)).Clone,
                calc=self._calc_torques),
            prerequisites_of_calc={self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort(
            "actuation", self._nu, self._calc_actuation,
            prerequisites_of_calc={self._torque_cache.ticket()})
        self.DeclareVectorOutputPort(
            "saturated", 1, self._calc_saturated,
            prerequisites_of_calc={self._torque_cache.ticket()})

    # -- public helpers -------------------------------------------------
    @property
    def effort_limits(self) -> np.ndarray:
        return self._limits.copy()

    # -- calc methods ---------------------------------------------------
    def _calc_torques(self, context, abstract) -> None:
        """Eq. (18): the unsaturated B^T tau (nu) for the inputs (one
        frame: this runs every control step)."""
        n = self._n
        x = self._x_in.Eval(context)
        x_d = self._xd_in.Eval(context)
        vd_cmd = self._a_in.Eval(context) - self._kd * (x[n:] - x_d[n:]) \
            - self._kp * (x[:n] - x_d[:n])
        plant = self._plant
        plant.SetPositionsAndVelocities(self._context, x)
        plant.CalcForceElementsContribution(self._context, self._forces)
        tau = plant.CalcInverseDynamics(self._context, vd_cmd, self._forces)
        abstract.set_value(tau if self._B_identity else self._B_T @ tau)

    def _calc_actuation(self, context, output: BasicVector) -> None:
        u = self._torque_cache.Eval(context)
        # clip(u, -limit, limit) as two ufuncs (np.clip costs several times
        # more per call).
        output.SetFromVector(np.minimum(np.maximum(u, self._neg_limits),
                                        self._limits))

    def _calc_saturated(self, context, output: BasicVector) -> None:
        u = self._torque_cache.Eval(context)
        output.SetAtIndex(0, float(np.count_nonzero(np.abs(u) > self._limits)))


def make_impedance_controller(plant: MultibodyPlant, config,
                              effort_limits=None) -> JointImpedanceController:
    """The controller with gains from a scenario `ImpedanceConfig`.

    The config holds 7 gains shared by both arms; they are tiled over the
    plant's n = 7 k velocities (k arms, in the plant's velocity order)."""
    n = plant.num_velocities()
    k = np.asarray(config.stiffness, dtype=float)
    d = np.asarray(config.damping, dtype=float)
    if n % k.size != 0:
        raise ValueError(f"impedance gains have {k.size} entries, which do "
                         f"not tile the plant's {n} velocities")
    reps = n // k.size
    return JointImpedanceController(plant, np.tile(k, reps), np.tile(d, reps),
                                    effort_limits=effort_limits)

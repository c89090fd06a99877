"""The free-space joint impedance controller of eq. (18).

    tau = M(q) (qdd_d - D_d (qd - qd_d) - K_d (q - q_d)) + H(q, qd)        (18)

M is the mass matrix and H(q, qd) = C(q, qd) qd - tau_g(q) the Coriolis,
centrifugal and gravity terms, both of the controller's OWN model of the
robot (its own plant context, never the simulated plant's).  As printed,
M(q) multiplies the whole PD term, so K_d and D_d are in acceleration units
(1/s^2 and 1/s): the same law, gain for gain, as Drake's
`InverseDynamicsController` (ki = 0), which is this controller's test
oracle.  It is built from Drake's C++ primitives, so no Python runs when
the torque is evaluated: Gain / Adder / Demultiplexer form the commanded
acceleration vd_cmd operation by operation as (18) writes it (rounded
exactly as the numpy expression would be), and `InverseDynamics` evaluates
M vd_cmd + C qd - tau_g as one recursive Newton-Euler pass, without forming
M.  (`InverseDynamicsController` itself is not used: its PID always has a
continuous integral state, which makes the simulator integrate the whole
diagram between the discrete plant's steps.)

Departures from the printed text: none in the law.  Added: the torques are
clipped to each actuator's effort limit (a C++ `Saturation`), and the
controller says how many were clipped (output `saturated`, a C++
`SymbolicVectorSystem` evaluated only when read: the reach job logs it),
because a real iiwa's drive clips too and a silent clip would hide a bad
reference.

Layer: systems.  No chain import.
"""

from __future__ import annotations

import numpy as np

from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics
from pydrake.symbolic import Expression, Variable, if_then_else
from pydrake.symbolic import abs as sym_abs
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (Adder, Demultiplexer, Gain,
                                       LinearSystem, MatrixGain, Multiplexer,
                                       Saturation, SymbolicVectorSystem)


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


def saturation_counter(limits: np.ndarray) -> SymbolicVectorSystem:
    """A C++ system whose output (1) counts the entries of its input u
    (limits.size) that a clip to [-limit, limit] changes: sum_i
    [|u_i| > limit_i], one symbolic expression (a Python LeafSystem would
    cost the simulator every step even when its output is never read)."""
    u = [Variable(f"u{i}") for i in range(limits.size)]
    count = Expression(0.0)
    for u_i, limit in zip(u, limits):
        count += if_then_else(sym_abs(u_i) > float(limit), 1.0, 0.0)
    return SymbolicVectorSystem(input=u, output=[count])


class JointImpedanceController(Diagram):
    """Joint impedance control, eq. (18), with torque saturation.

    Ports (n = plant.num_velocities(), nu = plant.num_actuated_dofs()):
      inputs
        estimated_state       (2n)  [q, qd] measured
        desired_state         (2n)  [q_d, qd_d]
        desired_acceleration  (n)   qdd_d (must be connected: use a
                                    ConstantVectorSource of zeros when there
                                    is no reference acceleration)
      outputs
        actuation             (nu)  clip(u, -limit, limit), u the
                                    controller's actuation for tau
        saturated             (1)   how many actuators were clipped (0..nu)

    For the dual-arm world, `plant` is `world.make_arms_plant(scenario).plant`
    and the state is [q_left, q_right, v_left, v_right], the actuation
    [tau_left, tau_right].  The law is direct feedthrough and (without
    integral action) stateless: it
    is evaluated whenever the (discrete, 1 kHz) simulated plant steps.

    Args:
      plant: a finalized, fully actuated MultibodyPlant with nq == nv (the
        controller's model; it must outlive the controller).
      stiffness: K_d diagonal, 1/s^2: a scalar or n entries.
      damping: D_d diagonal, 1/s: a scalar or n entries.
      integral_gain: K_i diagonal, 1/s^3 (a scalar or n entries; None or
        0: none): adds tau_i = - K_i / (M(q0)^-1)_ii integral (q - q_d) dt to the
        torque, a discrete integrator at `period` s (docs/robot.md: it
        removes the steady offset that the model's gravity and the
        unmodelled friction leave); output `integral_torque` (n) is tau_i.
      integral_hold: declare the input `integral_hold` (1): while it is
        > 0.5 (another controller drives the arms) the integral holds.
      effort_limits: nu clip limits (N m); None takes the plant actuators'
        effort limits (inf where unset).
      plant_context: optional context whose parameters the controller copies.
    """

    def __init__(self, plant: MultibodyPlant, stiffness, damping,
                 effort_limits=None, plant_context=None,
                 integral_gain=None, period: float = 0.001,
                 integral_hold: bool = False):
        super().__init__()
        if not plant.is_finalized():
            raise ValueError("JointImpedanceController: the plant must be "
                             "finalized")
        n = plant.num_velocities()
        if plant.num_positions() != n:
            raise ValueError("JointImpedanceController needs nq == nv; got "
                             f"nq={plant.num_positions()}, nv={n}")
        nu = plant.num_actuated_dofs()
        kp = _per_dof("stiffness", stiffness, n)
        kd = _per_dof("damping", damping, n)
        if effort_limits is None:
            self._limits = plant_effort_limits(plant)
        else:
            self._limits = _per_dof("effort_limits", effort_limits, nu)
        builder = DiagramBuilder()
        # vd_cmd = qdd_d - D_d (qd - qd_d) - K_p (q - q_d), operation by
        # operation as written (so rounded exactly as the formula):
        # e = x + (-x_d); (-K) e = [-K_p e_q, -D_d e_v]; qdd_d + (-D_d e_v)
        # + (-K_p e_q).
        negate = builder.AddNamedSystem("negated_desired_state",
                                        Gain(-1.0, 2 * n))
        error = builder.AddNamedSystem("state_error", Adder(2, 2 * n))
        gains = builder.AddNamedSystem("gains", Gain(-np.concatenate(
            [kp, kd])))
        split = builder.AddNamedSystem("split", Demultiplexer([n, n]))
        ki = (np.zeros(n) if integral_gain is None
              else _per_dof("integral_gain", integral_gain, n))
        integral = bool(np.any(ki > 0))
        command = builder.AddNamedSystem("commanded_acceleration",
                                         Adder(3, n))
        # tau = M vd_cmd + C qd - tau_g: one recursive Newton-Euler pass.
        dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(
            plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics,
            plant_context))
        clip = builder.AddNamedSystem("effort_limits", Saturation(
            -self._limits, self._limits))
        count = builder.AddNamedSystem("saturation_count",
                                       saturation_counter(self._limits))
        builder.ConnectInput(builder.ExportInput(error.get_input_port(0),
                                                 "estimated_state"),
                             dynamics.get_input_port_estimated_state())
        builder.ExportInput(negate.get_input_port(), "desired_state")
        builder.ExportInput(command.get_input_port(0), "desired_acceleration")
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(error.get_output_port(), gains.get_input_port())
        builder.Connect(gains.get_output_port(), split.get_input_port())
        builder.Connect(split.get_output_port(1), command.get_input_port(1))
        builder.Connect(split.get_output_port(0), command.get_input_port(2))
        builder.Connect(command.get_output_port(),
                        dynamics.get_input_port_desired_acceleration())
        torque = dynamics.get_output_port_generalized_force()
        # The actuation u = B^T tau (exact for a fully actuated plant, B a
        # permutation; B = I, the usual case, needs no product).
        B_T = plant.MakeActuationMatrix().T
        if not (B_T.shape == (n, n) and np.array_equal(B_T, np.eye(n))):
            to_actuation = builder.AddNamedSystem("actuation_map",
                                                  MatrixGain(B_T))
            builder.Connect(torque, to_actuation.get_input_port())
            torque = to_actuation.get_output_port()
        if integral:
            torque = self._add_integral(builder, plant, plant_context, ki,
                                        period, error, torque,
                                        integral_hold)
        builder.Connect(torque, clip.get_input_port())
        builder.Connect(torque, count.get_input_port())
        builder.ExportOutput(clip.get_output_port(), "actuation")
        builder.ExportOutput(count.get_output_port(), "saturated")
        builder.BuildInto(self)

    def _add_integral(self, builder, plant, plant_context, ki, period,
                      error, torque, hold: bool):
        """The integral action: tau + tau_i, tau_i = -K z (exported as
        `integral_torque`), z_{k+1} = z_k + h e_k, e = q - q_d (zero while
        the `integral_hold` input is > 0.5, when declared), K = K_i /
        (M(q0)^-1)_ii (N m / (rad s)), a discrete LinearSystem at
        `period`."""
        n = ki.size
        context = (plant_context if plant_context is not None
                   else plant.CreateDefaultContext())
        # Each joint's smallest effective inertia 1 / (M^-1)_ii: the
        # conservative scale (M_ii itself over-states a coupled joint's).
        gain = ki / np.diag(np.linalg.inv(plant.CalcMassMatrix(context)))
        e_q = builder.AddNamedSystem("position_error", MatrixGain(
            np.hstack([np.eye(n), np.zeros((n, n))])))
        builder.Connect(error.get_output_port(), e_q.get_input_port())
        e = e_q.get_output_port()
        if hold:
            x = [Variable(f"e{i}") for i in range(n)] + [Variable("hold")]
            gate = builder.AddNamedSystem("integral_gate", SymbolicVectorSystem(
                input=x, output=[if_then_else(x[n] > 0.5, 0.0, x[i])
                                 for i in range(n)]))
            mux = builder.AddNamedSystem("integral_gate_inputs",
                                         Multiplexer([n, 1]))
            builder.Connect(e, mux.get_input_port(0))
            builder.ExportInput(mux.get_input_port(1), "integral_hold")
            builder.Connect(mux.get_output_port(0), gate.get_input_port())
            e = gate.get_output_port()
        I, Z = np.eye(n), np.zeros((n, n))
        accumulate = builder.AddNamedSystem(
            "position_error_integral",
            LinearSystem(I, period * I, -np.diag(gain), Z, period))
        builder.Connect(e, accumulate.get_input_port())
        builder.ExportOutput(accumulate.get_output_port(), "integral_torque")
        total = builder.AddNamedSystem("integral_sum", Adder(2, n))
        builder.Connect(torque, total.get_input_port(0))
        builder.Connect(accumulate.get_output_port(), total.get_input_port(1))
        return total.get_output_port()

    @property
    def effort_limits(self) -> np.ndarray:
        return self._limits.copy()


def make_impedance_controller(plant: MultibodyPlant, config,
                              effort_limits=None,
                              integral_hold: bool = False
                              ) -> JointImpedanceController:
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
    ki = np.asarray(getattr(config, "integral_gain", [0.0]), dtype=float)
    return JointImpedanceController(
        plant, np.tile(k, reps), np.tile(d, reps),
        effort_limits=effort_limits,
        integral_gain=(np.tile(ki, n // ki.size) if np.any(ki > 0)
                       else None), integral_hold=integral_hold)

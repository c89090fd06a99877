"""`ContactObserver`: each pad's normal force from the arms' own
proprioception, in free space and in contact.

Every `period` (4 ms by default), on the arms' own model (an ArmModel,
never the simulated plant; the contact chain's is shared, so that on the
ticks the two meet M, C v, g and J are computed once for both): the
momentum observer of support.py eq. (1) on the commanded torque (the
selector's choice: u2 in free space, u1 in contact) and the robot's
measured state (the encoders and the velocity estimate), started at the
first tick and never reset; then per arm the pad force F that explains
its 7 residual torques (`fusion.pad_force`) and its component along the
pad's normal into the face, f_n (`fusion` module doc).

The command changes every 1 ms; the observer reads its integral instead
(`torque_integral`, int tau dt, summed at 1 kHz by a C++
DiscreteTimeIntegrator, `add_torque_integral`), so that it integrates the
torque exactly while its own Python update runs at a quarter of the rate:
eq. (1)'s tau over a period is the integral's increment over it; the
model's terms (-D v + C^T v - g + r, smooth in the state) are integrated
at the observer's period.

`add_torque_integral` subtracts `bias` from the command before the sum:
the hand-over connects u2's integral torque (held in contact, where u1
carries it).  What the integral adds is the model's gravity error and the
friction it does not know, so the residual of the command without it
holds the external torque rather than that error (the same reading as
the grip-load observer's, docs/robot.md).

Ports
  inputs   robot_state (28) [q, v] measured; torque_integral (14)
  outputs  normal_forces (2): f_n per pad [left, right], N (> 0: the pad
           pushes into the face); fit_residual (2): per arm the RMS of the
           joint torques the pad force leaves unexplained, N m
  discrete state: the memory r, integral, p0, the torque integral and
  the model's terms at the last tick, started (71); the outputs (4)

Layer: systems.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import LinearSystem, Multiplexer

from drake_handover.confidence.fusion import pad_force
from drake_handover.control import support
from drake_handover.control.packing import packed_slices
from drake_handover.systems.arm_model import ArmModel, observer_model
from drake_handover.systems.support_estimator import joint_damping


class ContactObserver(LeafSystem):
    """See the module doc.  `plant`: the arms-only plant (nq = nv = 14);
    `pad_frames`: its (left, right) pad_contact frames; `gain`: the
    observer's bandwidth K, 1/s (K period < 1); `arm_model`: an ArmModel
    of `plant` and these frames to share, None: its own."""

    def __init__(self, plant, pad_frames, gain: float,
                 period: float = 0.004, arm_model: ArmModel | None = None,
                 filter_hz: float = 0.0):
        super().__init__()
        pad_frames = tuple(pad_frames)
        self._model = observer_model("ContactObserver", plant, pad_frames,
                                     gain, period, arm_model)
        self._n = n = plant.num_velocities()
        self._half = n // 2
        self._gain, self._period = float(gain), float(period)
        self._damping = joint_damping(plant)
        self._zero = np.zeros(n)
        # The normal forces' first-order low-pass (0: none).
        self._alpha = (1.0 - math.exp(-2.0 * math.pi * filter_hz * period)
                       if filter_hz > 0 else 1.0)
        self._x_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._tau_in = self.DeclareVectorInputPort("torque_integral", n)
        self._mem, size = packed_slices([("r", n), ("integral", n),
                                         ("p0", n), ("tau_sum", n),
                                         ("model", n), ("started", 1)])
        self._r_at, self._int_at, self._p0_at, self._sum_at, \
            self._model_at = (self._mem[k] for k in (
                "r", "integral", "p0", "tau_sum", "model"))
        self._started = self._mem["started"].start
        self._mem_state = self.DeclareDiscreteState(size)
        self._out_state = self.DeclareDiscreteState(np.zeros(4))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self._forces = self.DeclareVectorOutputPort(
            "normal_forces", 2, self._calc_forces,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._out_state)})
        self.DeclareVectorOutputPort(
            "fit_residual", 2, self._calc_residual,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._out_state)})

    def _calc_forces(self, context, output):
        output.SetFromVector(
            context.get_discrete_state(self._out_state).value()[:2])

    def _calc_residual(self, context, output):
        output.SetFromVector(
            context.get_discrete_state(self._out_state).value()[2:])

    def _update(self, context, discrete_state):
        mem = context.get_discrete_state(self._mem_state).get_value()
        n, model = self._n, self._model
        x = self._x_in.Eval(context)
        terms = model.terms(x)
        v = x[n:]
        mom = terms.M.dot(v)
        new_mem = mem.copy()
        tau_sum = self._tau_in.Eval(context)
        new_mem[self._sum_at] = tau_sum
        # The model's terms of eq. (1) now, -D v + C^T v - g (g is -tau_g,
        # Drake's sign).
        model_now = (model.coriolis_transpose(x) + terms.gravity
                     - self._damping * v)
        new_mem[self._model_at] = model_now
        if mem[self._started] < 0.5:
            new_mem[self._p0_at] = mom
            new_mem[self._started] = 1.0
            r = np.zeros(n)
        else:
            # Eq. (1) over the period: the command's exact mean (its
            # integral's increment) plus the model's terms by the
            # trapezoid (the mean of their values at both ends: a 4 ms
            # rectangle mis-read the fast start of the approach by tens
            # of newtons), then support.observer_step with no further
            # model term.
            tau = ((tau_sum - mem[self._sum_at]) / self._period
                   + 0.5 * (model_now + mem[self._model_at]))
            zero = self._zero
            r, integral = support.observer_step(
                mem[self._r_at], mem[self._int_at], mom, mem[self._p0_at],
                tau, zero, zero, zero, self._gain, self._period)
            new_mem[self._r_at] = r
            new_mem[self._int_at] = integral
        discrete_state.set_value(self._mem_state, new_mem)
        out = context.get_discrete_state(self._out_state).get_value().copy()
        h, a = self._half, self._alpha
        for i, (rows, cols) in enumerate(((slice(3, 6), slice(0, h)),
                                          (slice(9, 12), slice(h, n)))):
            F, residual = pad_force(terms.J_blk[rows, cols], r[cols])
            f_n = float(terms.R_WC[i][:, 2].dot(F))
            out[i] = f_n if a >= 1.0 else out[i] + a * (f_n - out[i])
            out[2 + i] = math.sqrt(float(residual.dot(residual)) / h)
        discrete_state.set_value(self._out_state, out)


def add_torque_integral(builder, command, bias=None, period: float = 0.001,
                        name: str = "observer_torque_integral"):
    """int (command - bias) dt at `period` in C++ (a discrete LinearSystem
    x += h u), output x + h u: the sum through the current tick's command,
    the one the measured state at this tick already reflects (the world
    plant's sampled state output; measured: with the sum through the
    previous tick only, the normal force's error in the closing phase had
    a std of 1.2 N, with this one 0.18 N, seed 0, ideal robot); returns
    the output port.  `bias` None: the command alone."""
    n = command.size()
    eye = np.eye(n)
    if bias is None:
        B, source = period * eye, command
    else:
        mux = builder.AddNamedSystem(f"{name}_inputs", Multiplexer([n, n]))
        builder.Connect(command, mux.get_input_port(0))
        builder.Connect(bias, mux.get_input_port(1))
        B, source = period * np.hstack([eye, -eye]), mux.get_output_port(0)
    integral = builder.AddNamedSystem(name, LinearSystem(
        eye, B, eye, B, period))
    builder.Connect(source, integral.get_input_port())
    return integral.get_output_port()

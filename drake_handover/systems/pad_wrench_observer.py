"""`PadWrenchObserver`: the pads' wrenches on the held box, without a force
sensor, for the grip-load coupling of the contact controller (grip_load.py).

Every `period` (1 kHz), on the arms' own model (an ArmModel, never the
simulated plant's contact results; the contact chain shares the
controller's, so M, C v, g and J are computed once per tick for both),
while the contact controller is active: the momentum
observer of support.py eq. (1) on the torque u1 commands and the encoders,
its residual r (14), and the least-squares pads' wrenches on the box that
explain it, F_obs = `support.pad_wrenches` (12, [m; f] per pad, world,
at each pad_contact origin).  The observer (re)starts (r = 0, p0 = M v) on
the first active tick, so a load is seen from ~1/K after the switch on; it
outputs NaN while inactive.  It assumes the torque applied is u1 while u1
is active (the selectors pass u_contact through in contact mode).

Ports
  inputs   robot_state (28) [q, v]; actuation (14) u1's torque;
           controller_status (4) the controller's qp_status (its
           QP_STATUS["active"])
  outputs  pad_wrenches (12, N and N m; NaN while inactive)
  discrete state: pad_wrenches (12); and the memory, one group read and
    written once per tick: residual r (14), integral (14), p0 (14),
    started (1)

Layer: systems.
"""

from __future__ import annotations

import numpy as np

from pydrake.systems.framework import LeafSystem

from drake_handover.control import support
from drake_handover.control.packing import packed_slices
from drake_handover.systems.arm_model import ArmModel, observer_model
from drake_handover.systems.projected_inverse_dynamics import QP_STATUS
from drake_handover.systems.support_estimator import joint_damping


class PadWrenchObserver(LeafSystem):
    """See the module doc.  `plant`: the arms-only plant (nq = nv = 14);
    `pad_frames`: its (left, right) pad_contact frames; `gain`: the
    observer bandwidth K, 1/s (K period < 1); `arm_model`: an ArmModel of
    `plant` and these frames to share (e.g. the contact controller's, which
    evaluates the same terms at the same state each tick), None: its own."""

    def __init__(self, plant, pad_frames, gain: float,
                 period: float = 0.001, arm_model: ArmModel | None = None):
        super().__init__()
        pad_frames = tuple(pad_frames)
        self._model = observer_model("PadWrenchObserver", plant, pad_frames,
                                     gain, period, arm_model)
        self._n = n = plant.num_velocities()
        self._gain, self._period = float(gain), float(period)
        self._damping = joint_damping(plant)
        self._x_in = self.DeclareVectorInputPort("robot_state", 2 * n)
        self._tau_in = self.DeclareVectorInputPort("actuation", n)
        self._status_in = self.DeclareVectorInputPort("controller_status",
                                                      len(QP_STATUS))
        # The observer's memory, one group (read and written once per
        # tick): r, the integral of eq. (1), p0 and started.
        self._mem, size = packed_slices([("r", n), ("integral", n),
                                         ("p0", n), ("started", 1)])
        self._started = self._mem["started"].start
        self._r_at, self._int_at, self._p0_at = (
            self._mem[k] for k in ("r", "integral", "p0"))
        # [r, integral] together: one write.
        self._r_int_at = slice(self._r_at.start, self._int_at.stop)
        self._mem_state = self.DeclareDiscreteState(size)
        self._F_state = self.DeclareDiscreteState(np.full(12, np.nan))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("pad_wrenches", self._F_state)

    def _update(self, context, discrete_state):
        mem = context.get_discrete_state(self._mem_state).get_value()
        started = mem[self._started] > 0.5
        if self._status_in.Eval(context)[QP_STATUS["active"]] < 0.5:
            if started:
                new_mem = mem.copy()
                new_mem[self._started] = 0.0
                discrete_state.set_value(self._mem_state, new_mem)
                discrete_state.set_value(self._F_state, np.full(12, np.nan))
            return
        n = self._n
        x = self._x_in.Eval(context)
        model = self._model
        terms = model.terms(x)
        v = x[n:]
        mom = terms.M.dot(v)
        new_mem = mem.copy()
        if not started:
            new_mem[self._p0_at] = mom
            new_mem[self._started] = 1.0
            r = np.zeros(n)
            new_mem[self._r_int_at] = 0.0
        else:
            # g of support.py eq. (1) is -tau_g (Drake's sign).
            r, integral = support.observer_step(
                mem[self._r_at], mem[self._int_at], mom, mem[self._p0_at],
                self._tau_in.Eval(context), self._damping * v,
                model.coriolis_transpose(x), -terms.gravity,
                self._gain, self._period)
            new_mem[self._r_at] = r
            new_mem[self._int_at] = integral
        discrete_state.set_value(self._mem_state, new_mem)
        discrete_state.set_value(self._F_state,
                                 support.pad_wrenches(terms.J_blk, r))

"""`CarriedLoadEstimator`: the mass the robots carry and whether the person
has let go, measured (numerics and equations in drake_handover/control/carried_load.py).

Every `period` (the QP's, 5 ms in the hand-over: the estimate's time
constants are 20 ms and more), from the momentum observer's pad wrenches on the
box (`PadWrenchObserver`: encoders and commanded torque, no force sensor)
and the controller's desired object state:
  * S = f_1,z + f_2,z, the measured mass of carried_load eq. (1) at the
    desired vertical acceleration, and its low-passes m_hat (eq. (2),
    `time_constant_s`; the controller's object mass) and m_fast
    (`fast_time_constant_s`, for the convergence test);
  * the load stiffness test of eq. (3) over the last `window_s` of the
    static support S - m_hat a_z against the box's height (the pads'
    midpoint from the encoders), while the desired height rises: the
    person has let go after `confirm_s` of consecutive passing windows
    (latched);
  * once let go and m_fast within `rel_tol` m_hat + `abs_tol` of m_hat:
    the load is carried (latched), and m_hat is held from then on.
While the observer has no estimate (NaN: the contact controller is not
active) the state is reset: m_hat is the prior, nothing is latched.

Ports
  inputs   observed_pad_wrenches (12) [m; f] per pad, world, N m and N
           (NaN: none); desired_object_state (9) [p_d, v_d, a_d];
           pad_positions (6) the pads' FK on the encoders [left, right]
  outputs  object_mass (1, kg) -> the contact controller's object_mass;
           load_carried (1, 0/1) -> the supervisor (the carry's gate);
           estimate (6): [m_hat, m_fast, support S (N), released (0/1),
           carried (0/1), the last window's load stiffness k_load (N/m;
           NaN: no decision)]
  discrete state: estimate (6); and the memory, one group: the confirm
    count, the ring's next slot and fill (3), the ring of (S_s, z_d)
    (S_s, z) (2 x window samples)

Layer: systems.  numpy, pydrake and carried_load only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pydrake.systems.framework import LeafSystem

from drake_handover.control import carried_load

# The estimate vector.
_M_HAT, _M_FAST, _SUPPORT, _RELEASED, _CARRIED, _STIFFNESS = range(6)


@dataclass(frozen=True)
class CarriedLoadParams:
    """The estimator's numbers (scenario `grasp.load_estimate_*`)."""
    #: The prior mass, kg (grasp.object_mass).
    prior_mass: float
    #: tau_m of eq. (2), s.
    time_constant_s: float = 0.1
    #: The faster low-pass of the convergence test, s.
    fast_time_constant_s: float = 0.02
    #: m_hat's upper clip, kg (the carry capacity).
    max_mass: float = 20.0
    #: T_w of eq. (3), s, and the least rise of z_d over it, m.
    window_s: float = 0.2
    rise_min_m: float = 0.004
    #: k_free of eq. (3), N/m.
    free_stiffness: float = 300.0
    #: Passing windows for this long in a row before "let go", s.
    confirm_s: float = 0.02
    #: The convergence test's tolerances (relative, kg).
    rel_tol: float = 0.03
    abs_tol: float = 0.02
    period: float = 0.001


class CarriedLoadEstimator(LeafSystem):
    """See the module doc."""

    def __init__(self, params: CarriedLoadParams):
        super().__init__()
        self._p = p = params
        self._n = n = max(1, int(round(p.window_s / p.period)))
        self._confirm = max(1, int(math.ceil(p.confirm_s / p.period - 1e-9)))
        self._wrench_in = self.DeclareVectorInputPort(
            "observed_pad_wrenches", 12)
        self._xd_in = self.DeclareVectorInputPort("desired_object_state", 9)
        self._pads_in = self.DeclareVectorInputPort("pad_positions", 6)
        self._x0 = np.array([p.prior_mass, p.prior_mass, np.nan, 0.0, 0.0,
                             np.nan])
        self._est_state = self.DeclareDiscreteState(self._x0)
        self._mem0 = np.zeros(3 + 2 * n)
        self._mem_state = self.DeclareDiscreteState(self._mem0)
        self.DeclarePeriodicDiscreteUpdateEvent(p.period, 0.0, self._update)
        est = {self.discrete_state_ticket(self._est_state)}
        self.DeclareVectorOutputPort(
            "object_mass", 1, lambda c, o: o.SetAtIndex(0, self._est(c)[
                _M_HAT]), prerequisites_of_calc=est)
        self.DeclareVectorOutputPort(
            "load_carried", 1, lambda c, o: o.SetAtIndex(0, self._est(c)[
                _CARRIED]), prerequisites_of_calc=est)
        self.DeclareStateOutputPort("estimate", self._est_state)

    @property
    def params(self) -> CarriedLoadParams:
        return self._p

    def _est(self, context) -> np.ndarray:
        return context.get_discrete_state(self._est_state).get_value()

    def _update(self, context, discrete_state):
        p, n = self._p, self._n
        F = self._wrench_in.Eval(context)
        S = float(F[5] + F[11])
        est = self._est(context)
        if not math.isfinite(S):
            if est[_RELEASED] or est[_M_HAT] != p.prior_mass or \
                    math.isfinite(est[_SUPPORT]):
                discrete_state.set_value(self._est_state, self._x0)
                discrete_state.set_value(self._mem_state, self._mem0)
            return
        xd = self._xd_in.Eval(context)
        v_z, a_z = float(xd[5]), float(xd[8])
        pads = self._pads_in.Eval(context)
        z = 0.5 * float(pads[2] + pads[5])
        m_hat, m_fast, _, released, carried, k_load = est.tolist()
        m_meas = carried_load.measured_mass(S, a_z)
        h = p.period
        if not carried:
            m_hat = carried_load.mass_step(m_hat, m_meas, h,
                                           p.time_constant_s, p.max_mass)
        m_fast = carried_load.mass_step(m_fast, m_meas, h,
                                        p.fast_time_constant_s,
                                        p.max_mass)
        mem = context.get_discrete_state(self._mem_state).get_value().copy()
        count, slot, fill = int(mem[0]), int(mem[1]), int(mem[2])
        S_s = S - m_hat * a_z
        i_S, i_z = 3 + slot, 3 + n + slot
        if not released:
            if fill >= n:
                dS, dz = S_s - float(mem[i_S]), z - float(mem[i_z])
                verdict = (carried_load.release_test(
                    dS, dz, p.free_stiffness, p.rise_min_m)
                    if v_z > 0.0 else None)
                k_load = math.nan if verdict is None else dS / dz
                if verdict is True:
                    count += 1
                elif verdict is False:
                    count = 0
                released = 1.0 if count >= self._confirm else 0.0
            mem[i_S], mem[i_z] = S_s, z
            mem[0], mem[1], mem[2] = count, (slot + 1) % n, min(fill + 1, n)
            discrete_state.set_value(self._mem_state, mem)
        if released and not carried and carried_load.converged(
                m_fast, m_hat, p.rel_tol, p.abs_tol):
            carried = 1.0
        discrete_state.set_value(self._est_state,
                                 [m_hat, m_fast, S, released, carried,
                                  k_load])

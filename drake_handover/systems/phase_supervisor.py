"""`PhaseSupervisor`: the hand-over's phases around the hybrid switch of eq. (9).

The paper switches u2 (free space, eq. 2b/9b) to u1 (contact, eq. 2a/9a)
when the confidence of contact exceeds delta_p, but says nothing about how
the free-space law reaches the contact in the first place, nor what happens
after the hand-over.  Our reading (documented in README/NOTES):

  APPROACH  the free-space chain (virtual object eqs. 14-16 -> IK -> joint
            impedance eq. 18) tracks the planner's pad references, which
            stop `standoff` outside the grab faces;
  CLOSING   once both pads are within `standoff + close_tolerance` of their
            measured grab points, the box (the planner's filtered estimate)
            moves slower than `close_max_speed`, and both pads' TANGENTIAL
            offsets from their grab points (the window-mean relative vector
            of eq. 8, its component across the pad normal) are below
            `align_tolerance` -- or have been near and slow for
            `align_timeout_s` without aligning -- for `close_dwell_s`, the
            references move along the desired pad normals, from the standoff to `squeeze`
            inside the faces (a minimum-jerk ramp over `close_duration_s`):
            u2 itself brings the pads INTO contact, so that the criterion
            fires at the true touch, not at the standoff.  (At the touch
            friction locks whatever tangential offset is left into the 6-D
            distance the criterion sees, hence the alignment.  An integral
            correction of that offset added to the planner's references
            does not work: the planner's coupling U_i (eq. 15) reads it as
            a lagging arm and drags the virtual object along: a positive
            feedback);
  CONTACT   from the first switch (the selector's mode, never this system's
            decision): the desired object trajectory of eq. (26) for the
            contact controller -- hold the pads' midpoint at the switch,
            lift by `lift_m` (the person lets go when the robots carry the
            weight), carry over the place target, lower onto the table;
            the IK's references follow the measured pads (so that u2 is
            continuous if the selector leaves contact);
  RETREAT   `settle_s` after the lowering (or as soon as the selector leaves
            contact by itself once the lowering is done), a commanded
            release: the decision
            value passed to the selector is overridden (P := 0 for the
            confidence rule, distance := +inf for the baselines) so the
            selector returns to u2, whose references open each pad along
            its normal and lift both away from the box.

Inputs
  planner_pad_positions (6), planner_pad_velocities (6),
  planner_pad_normals (6)   the VirtualObjectPlanner's references
  pad_positions (6), pad_normals (6)   forward kinematics of the encoders
  grab_points (6)           the mocap's grab points
  object_estimate (6)       the planner's filtered box [position, velocity]
  mean_relative (6)         the estimator's window-mean pads - grab points
  mode (1)                  the selector's mode (0 free, 1 contact)
  decision (1)              the estimator's output the selector decides on
Outputs
  desired_pad_positions (6), desired_pad_velocities (6),
  desired_pad_normals (6)   -> CentralizedIk
  desired_object_state (9)  [p, v, a] of the object centre -> contact ctrl
  decision (1)              -> selector (overridden after the release)
  phase (1)                 0 approach, 1 closing, 2 contact, 3 retreat

Layer: systems.  numpy and pydrake only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pydrake.systems.framework import BasicVector, LeafSystem

APPROACH, CLOSING, CONTACT, RETREAT = 0, 1, 2, 3

# State layout.
_PHASE, _T_NEAR, _T_CLOSE, _T_SWITCH, _T_RELEASE = 0, 1, 2, 3, 4
_P0 = 5            # 3: the pads' midpoint at the switch
_PADS_R = 8        # 6: pad positions at the release
_NORMALS_R = 14    # 6: pad normals at the release
_T_SLOW = 20       # since when both pads are near and the box slow
_SIZE = 21


def min_jerk(tau: float) -> tuple[float, float, float]:
    """s, ds/dtau, d2s/dtau2 of 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, 1]."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    return (tau ** 3 * (10 - 15 * tau + 6 * tau * tau),
            30 * tau * tau * (1 - tau) ** 2,
            60 * tau * (1 - tau) * (1 - 2 * tau))


@dataclass
class PhaseParams:
    """The supervisor's numbers (from scenario.handover/planner/world)."""
    standoff: float
    close_tolerance: float
    close_max_speed: float
    align_tolerance: float
    align_timeout_s: float
    close_dwell_s: float
    close_duration_s: float
    squeeze: float
    lift: float
    lift_delay_s: float
    lift_duration_s: float
    carry_delay_s: float
    carry_duration_s: float
    lower_duration_s: float
    settle_s: float
    place_xy: tuple
    # Desired object height at the end of the lowering (rest - press), m.
    place_z: float
    retreat_opening: float
    retreat_lift: float
    retreat_duration_s: float
    # The decision value that means "free" for the selector in use.
    release_value: float = 0.0
    period: float = 0.001

    @property
    def release_delay_s(self) -> float:
        """From the switch to the commanded release."""
        return (self.carry_delay_s + self.carry_duration_s
                + self.lower_duration_s + self.settle_s)


class PhaseSupervisor(LeafSystem):
    """See the module docstring."""

    def __init__(self, params: PhaseParams):
        super().__init__()
        self._p = params
        v6 = lambda name: self.DeclareVectorInputPort(name, 6)  # noqa: E731
        self._plan_p = v6("planner_pad_positions")
        self._plan_v = v6("planner_pad_velocities")
        self._plan_n = v6("planner_pad_normals")
        self._pads = v6("pad_positions")
        self._normals = v6("pad_normals")
        self._grabs = v6("grab_points")
        self._object = v6("object_estimate")
        self._mean_rel = v6("mean_relative")
        self._mode = self.DeclareVectorInputPort("mode", 1)
        self._decision = self.DeclareVectorInputPort("decision", 1)
        x0 = np.full(_SIZE, np.nan)
        x0[_PHASE] = APPROACH
        self._state = self.DeclareDiscreteState(x0)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        self.DeclareVectorOutputPort("desired_pad_positions", 6,
                                     lambda c, o: self._calc_pads(c, o, 0))
        self.DeclareVectorOutputPort("desired_pad_velocities", 6,
                                     lambda c, o: self._calc_pads(c, o, 1))
        self.DeclareVectorOutputPort("desired_pad_normals", 6,
                                     lambda c, o: self._calc_pads(c, o, 2))
        self.DeclareVectorOutputPort("desired_object_state", 9,
                                     self._calc_object)
        self.DeclareVectorOutputPort("decision", 1, self._calc_decision)
        self.DeclareVectorOutputPort(
            "phase", 1, lambda c, o: o.SetAtIndex(0, self._x(c)[_PHASE]),
            prerequisites_of_calc={self.discrete_state_ticket(self._state)})

    @property
    def params(self) -> PhaseParams:
        return self._p

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    # -- the phase machine (1 kHz) --------------------------------------
    def _update(self, context, discrete_state) -> None:
        p, t = self._p, context.get_time()
        x = np.array(self._x(context))
        phase = int(x[_PHASE])
        mode = self._mode.Eval(context)[0] > 0.5
        pads = np.asarray(self._pads.Eval(context)).reshape(2, 3)
        if phase in (APPROACH, CLOSING) and mode:
            x[_PHASE] = CONTACT
            x[_T_SWITCH] = t
            x[_P0:_P0 + 3] = pads.mean(axis=0)
        elif phase == APPROACH:
            grabs = np.asarray(self._grabs.Eval(context)).reshape(2, 3)
            speed = np.linalg.norm(self._object.Eval(context)[3:])
            near = bool(np.all(np.linalg.norm(pads - grabs, axis=1)
                               <= p.standoff + p.close_tolerance))
            near = near and speed <= p.close_max_speed
            if not near:
                x[_T_SLOW] = np.nan
            elif math.isnan(x[_T_SLOW]):
                x[_T_SLOW] = t
            aligned = bool(np.all(np.linalg.norm(
                self._tangential(context), axis=1) <= p.align_tolerance))
            near = near and (aligned or t - x[_T_SLOW] >=
                             p.align_timeout_s - 1e-9)
            if not near:
                x[_T_NEAR] = np.nan
            elif math.isnan(x[_T_NEAR]):
                x[_T_NEAR] = t
            if near and t - x[_T_NEAR] >= p.close_dwell_s - 1e-9:
                x[_PHASE] = CLOSING
                x[_T_CLOSE] = t
        elif phase == CONTACT and (
                t - x[_T_SWITCH] >= p.release_delay_s - 1e-9
                or (not mode and t - x[_T_SWITCH]
                    >= p.release_delay_s - p.settle_s - 1e-9)):
            # The timed release, or the selector left contact by itself
            # once the box was lowered onto the target (pressing it into
            # the table can creep the pads past delta): release from where
            # the pads are, rather than let u2 chase the planner's
            # references, which follow the very box it would drag away.
            x[_PHASE] = RETREAT
            x[_T_RELEASE] = t
            x[_PADS_R:_PADS_R + 6] = pads.reshape(-1)
            x[_NORMALS_R:_NORMALS_R + 6] = self._normals.Eval(context)
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)

    def _tangential(self, context) -> np.ndarray:
        """(2, 3): the window-mean pad - grab point offsets across the
        desired pad normals."""
        m = np.asarray(self._mean_rel.Eval(context)).reshape(2, 3)
        n = np.asarray(self._plan_n.Eval(context)).reshape(2, 3)
        return m - np.sum(m * n, axis=1, keepdims=True) * n

    # -- outputs ----------------------------------------------------------
    def _closing_offset(self, x, t) -> tuple[float, float]:
        """(s, ds/dt): how far the references have moved from the standoff
        into the faces (0 before the closing)."""
        if math.isnan(x[_T_CLOSE]):
            return 0.0, 0.0
        p = self._p
        s, ds, _ = min_jerk((t - x[_T_CLOSE]) / p.close_duration_s)
        depth = p.standoff + p.squeeze
        return depth * s, depth * ds / p.close_duration_s

    def _calc_pads(self, context, output: BasicVector, which: int) -> None:
        p, t = self._p, context.get_time()
        x = self._x(context)
        phase = int(x[_PHASE])
        mode = self._mode.Eval(context)[0] > 0.5
        if phase == RETREAT:
            normals = x[_NORMALS_R:_NORMALS_R + 6].reshape(2, 3)
            if which == 2:
                output.SetFromVector(normals.reshape(-1))
                return
            s, ds, _ = min_jerk((t - x[_T_RELEASE]) / p.retreat_duration_s)
            up = np.array([0.0, 0.0, 1.0])
            move = np.array([-p.retreat_opening * n + p.retreat_lift * up
                             for n in normals])
            if which == 0:
                out = x[_PADS_R:_PADS_R + 6].reshape(2, 3) + s * move
            else:
                out = (ds / p.retreat_duration_s) * move
            output.SetFromVector(out.reshape(-1))
            return
        if phase == CONTACT and mode:
            # u1 drives the arms; u2's references follow the measured pads.
            if which == 0:
                output.SetFromVector(self._pads.Eval(context))
            elif which == 1:
                output.SetFromVector(np.zeros(6))
            else:
                output.SetFromVector(self._normals.Eval(context))
            return
        normals = np.asarray(self._plan_n.Eval(context)).reshape(2, 3)
        if which == 2:
            output.SetFromVector(normals.reshape(-1))
            return
        s, ds = self._closing_offset(x, t)
        if which == 0:
            out = np.asarray(self._plan_p.Eval(context)).reshape(2, 3) + \
                s * normals
        else:
            out = np.asarray(self._plan_v.Eval(context)).reshape(2, 3) + \
                ds * normals
        output.SetFromVector(out.reshape(-1))

    def object_reference(self, t_since: float, p0: np.ndarray):
        """[p, v, a] of the desired object centre t_since after the switch
        (eq. 26's x_d): hold, lift, carry, lower; min-jerk segments."""
        p = self._p
        lifted = p0 + [0.0, 0.0, p.lift]
        above = np.array([p.place_xy[0], p.place_xy[1], lifted[2]])
        placed = np.array([p.place_xy[0], p.place_xy[1], p.place_z])
        t_lower = p.carry_delay_s + p.carry_duration_s
        segments = ((p.lift_delay_s, p.lift_duration_s, p0, lifted),
                    (p.carry_delay_s, p.carry_duration_s, lifted, above),
                    (t_lower, p.lower_duration_s, above, placed))
        pos, vel, acc = np.array(p0, float), np.zeros(3), np.zeros(3)
        for start, duration, a, b in segments:
            if t_since < start:
                break
            s, ds, dds = min_jerk((t_since - start) / duration)
            pos = a + s * (b - a)
            vel = ds / duration * (b - a)
            acc = dds / duration ** 2 * (b - a)
        return pos, vel, acc

    def _calc_object(self, context, output: BasicVector) -> None:
        x = self._x(context)
        if math.isnan(x[_T_SWITCH]):
            # Before the latch (the switch tick itself): hold the pads' midpoint.
            mid = np.asarray(self._pads.Eval(context)).reshape(2, 3).mean(0)
            output.SetFromVector(np.concatenate([mid, np.zeros(6)]))
            return
        pos, vel, acc = self.object_reference(
            context.get_time() - x[_T_SWITCH], x[_P0:_P0 + 3])
        output.SetFromVector(np.concatenate([pos, vel, acc]))

    def _calc_decision(self, context, output: BasicVector) -> None:
        if int(self._x(context)[_PHASE]) == RETREAT:
            output.SetAtIndex(0, self._p.release_value)
        else:
            output.SetAtIndex(0, self._decision.Eval(context)[0])

    # -- read-outs ---------------------------------------------------------
    def switch_time(self, context) -> float:
        """The time of the first switch to contact (NaN if none)."""
        return float(self._x(context)[_T_SWITCH])

    def close_time(self, context) -> float:
        return float(self._x(context)[_T_CLOSE])

    def release_time(self, context) -> float:
        """The time of the commanded release (NaN if none)."""
        return float(self._x(context)[_T_RELEASE])

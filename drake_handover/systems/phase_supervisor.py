"""`PhaseSupervisor`: the hand-over's phases (`drake_handover.planning.phases`) as a
LeafSystem.  The phase machine, the closing references for u2, the object
trajectory for u1 and the release override are the pure functions of
`phases`; this wrapper keeps their state and ticks them every `params.period`
(the IK's period).

Inputs
  planner_pad_positions (6), planner_pad_velocities (6),
  planner_pad_normals (6)   the VirtualObjectPlanner's references
  pad_positions (6), pad_normals (6)   forward kinematics of the encoders
  grab_points (6)           the mocap's grab points
  object_estimate (6)       the planner's filtered box [position, velocity]
  mean_relative (6)         the estimator's window-mean pads - grab points
  mode (1)                  the selector's mode (0 free, 1 contact)
  decision (1)              the estimator's output the selector decides on
  load_carried (1)          optional: the robots carry the box alone (> 0.5;
                            CarriedLoadEstimator's), the gate of the lift
                            steps and the carry (`PhaseParams.lift_plan`);
                            unconnected: always carried
Outputs
  desired_pad_positions (6), desired_pad_velocities (6),
  desired_pad_normals (6)   -> CentralizedIk (`phases.pad_references`)
  desired_object_state (9)  [p, v, a] of the object centre -> contact ctrl
                            (`phases.object_reference`)
  decision (1)              -> selector (`phases.decision_override`)
  phase (1)                 `phases.Phase`: 0 approach, 1 closing,
                            2 contact, 3 retreat
  planner_enabled (1)       1 while the planner is read (approach and
                            closing), else 0 -> the planner's `enabled`
Discrete state: one vector (NaN until set) of phase, t_near, t_slow,
  t_close, t_switch, t_release, t_exit, t_reclose, t_reentry, t_carried
  (s), p0 (3, m),
  p_reentry (3, m), pads_release, normals_release, pads_exit, normals_exit
  (6 each, m), reclose_depth (2, m) -- the fields of
  `phases.SupervisorState` (the safe exit: its module doc).  It is unpacked
  into a SupervisorState once per change (a cache entry shared by the
  outputs), a tick evaluates only the inputs its phase reads
  (`phases.step`), and a tick that changes nothing writes nothing.  Two
  one-element groups, the phase and planner_enabled, are written when the
  phase changes and are the state outputs of those names.  Each other
  output declares what it depends on, so that it is recomputed only when
  that changes: the decision on the phase and the decision input; the
  object reference also on the time and the measured pads; the pad
  references (read by the IK every 5 ms) on those, the mode and the
  planner's references (evaluated only in the phases that read them).

Layer: systems.  numpy, pydrake and `phases` only.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_handover.planning import phases
from drake_handover.planning.phases import (Phase, PhaseParams,  # noqa: F401
                                   SupervisorInputs, SupervisorState)
from drake_handover.control.packing import packed_slices
from drake_handover.planning.trajectories import object_state

_TIMES = ("t_near", "t_slow", "t_close", "t_switch", "t_release", "t_exit",
          "t_reclose", "t_reentry", "t_carried")
# The vector fields of SupervisorState and their shapes.
_VECTORS = {"p0": (3,), "p_reentry": (3,), "pads_release": (2, 3),
            "normals_release": (2, 3), "pads_exit": (2, 3),
            "normals_exit": (2, 3), "reclose_depth": (2,)}
# Their places in the state vector: phase, the times (together), the
# vectors.
_LAYOUT, _SIZE = packed_slices(
    [("phase", 1), ("times", len(_TIMES))]
    + [(name, int(np.prod(shape))) for name, shape in _VECTORS.items()])
_PHASE = _LAYOUT["phase"].start


def _pack(s: SupervisorState) -> np.ndarray:
    x = np.empty(_SIZE)
    x[_PHASE] = float(s.phase)
    x[_LAYOUT["times"]] = [getattr(s, name) for name in _TIMES]
    for name in _VECTORS:
        x[_LAYOUT[name]] = np.asarray(getattr(s, name), float).reshape(-1)
    return x


def _unpack(x) -> SupervisorState:
    times = x[_LAYOUT["times"]].tolist()
    return SupervisorState(
        phase=Phase(int(x[_PHASE])), **dict(zip(_TIMES, times)),
        **{name: np.array(x[_LAYOUT[name]]).reshape(shape)
           for name, shape in _VECTORS.items()})


def _planner_enabled(phase: Phase) -> float:
    """1 while the planner's references and estimate are read (approach,
    closing; the phases only move forward), else 0."""
    return 1.0 if phase in (Phase.APPROACH, Phase.CLOSING) else 0.0


class _LazyInputs:
    """One tick's `SupervisorInputs`, each port evaluated when first read
    (a tick in CONTACT reads the mode and the time, rarely the pads)."""

    def __init__(self, sup: "PhaseSupervisor", context):
        self._sup, self._context = sup, context
        self.t = context.get_time()

    def __getattr__(self, name):
        sup, c = self._sup, self._context
        if name == "mode":
            value = sup._mode.Eval(c)[0] > 0.5
        elif name == "load_carried":
            port = sup._load_carried
            value = (not port.HasValue(c)) or port.Eval(c)[0] > 0.5
        elif name == "object_velocity":
            value = np.asarray(sup._object.Eval(c))[3:]
        else:
            value = sup._rows(sup._row_inputs[name], c)
        setattr(self, name, value)
        return value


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
        self._load_carried = self.DeclareVectorInputPort("load_carried", 1)
        # SupervisorInputs' (2, 3) fields -> their ports.
        self._row_inputs = {
            "pads": self._pads, "pad_normals": self._normals,
            "grabs": self._grabs, "mean_relative": self._mean_rel,
            "planner_normals": self._plan_n}
        self._state = self.DeclareDiscreteState(_pack(SupervisorState()))
        # The phase and whether the planner is read, as their own groups
        # (written only when the phase changes; state outputs, no calc).
        self._phase = self.DeclareDiscreteState([float(Phase.APPROACH)])
        self._planner_enabled = self.DeclareDiscreteState(
            [_planner_enabled(Phase.APPROACH)])
        self._memo = None             # (state bytes, _calc_unpacked's value)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        state = self.discrete_state_ticket(self._state)
        ticket = lambda port: port.ticket()  # noqa: E731
        # The state as a SupervisorState (and the object timeline of its
        # p0, and whether the object reference is that timeline itself:
        # `phases.plain_timeline`), unpacked once per change.
        self._unpacked = self.DeclareCacheEntry(
            "supervisor state", ValueProducer(
                allocate=AbstractValue.Make(
                    (SupervisorState(), None, False)).Clone,
                calc=self._calc_unpacked), {state})
        # The three pad references come from one phases.pad_references
        # call per change of what they read, shared by the three outputs.
        self._refs = self.DeclareCacheEntry(
            "pad references", ValueProducer(
                allocate=AbstractValue.Make(np.zeros((3, 6))).Clone,
                calc=self._calc_references),
            {state, self.time_ticket()} | {ticket(port) for port in (
                self._mode, self._plan_p, self._plan_v, self._plan_n,
                self._pads, self._normals)})
        refs = {self._refs.ticket()}
        self.DeclareVectorOutputPort("desired_pad_positions", 6,
                                     lambda c, o: self._calc_pads(c, o, 0),
                                     prerequisites_of_calc=refs)
        self.DeclareVectorOutputPort("desired_pad_velocities", 6,
                                     lambda c, o: self._calc_pads(c, o, 1),
                                     prerequisites_of_calc=refs)
        self.DeclareVectorOutputPort("desired_pad_normals", 6,
                                     lambda c, o: self._calc_pads(c, o, 2),
                                     prerequisites_of_calc=refs)
        self.DeclareVectorOutputPort(
            "desired_object_state", 9, self._calc_object,
            prerequisites_of_calc={state, self.time_ticket(),
                                   ticket(self._pads)})
        self.DeclareVectorOutputPort(
            "decision", 1, self._calc_decision,
            prerequisites_of_calc={self.discrete_state_ticket(self._phase),
                                   ticket(self._decision)})
        self.DeclareStateOutputPort("phase", self._phase)
        self.DeclareStateOutputPort("planner_enabled", self._planner_enabled)

    @property
    def params(self) -> PhaseParams:
        return self._p

    # -- state <-> phases.SupervisorState ---------------------------------
    def _value(self, context) -> np.ndarray:
        return context.get_discrete_state(self._state).get_value()

    def _calc_unpacked(self, context, value) -> None:
        # Every tick marks the state changed, but it seldom is: the last
        # unpacking is reused when the vector is the same (a pure function
        # of it, so the memo is right for any context).
        x = self._value(context)
        key = x.tobytes()
        if self._memo is None or self._memo[0] != key:
            s = _unpack(x)
            timeline = (None if np.isnan(s.p0[0])
                        else phases.contact_timeline(s, self._p))
            self._memo = (key, (s, timeline, phases.plain_timeline(s)))
        value.set_value(self._memo[1])

    def state(self, context) -> SupervisorState:
        """The supervisor's state in `context`."""
        return self._unpacked.Eval(context)[0]

    def _rows(self, port, context) -> np.ndarray:
        return np.asarray(port.Eval(context)).reshape(2, 3)

    def _mode_on(self, context) -> bool:
        return self._mode.Eval(context)[0] > 0.5

    # -- the phase machine ------------------------------------------------
    def _update(self, context, discrete_state) -> None:
        state = self._unpacked.Eval(context)[0]
        new = phases.step(state, _LazyInputs(self, context), self._p)
        if new is not state:
            discrete_state.set_value(self._state, _pack(new))
            if new.phase != state.phase:
                discrete_state.set_value(self._phase, [float(new.phase)])
                discrete_state.set_value(self._planner_enabled,
                                         [_planner_enabled(new.phase)])

    # -- outputs ----------------------------------------------------------
    def _calc_references(self, context, value) -> None:
        # Each input only in the phases that read it (`pad_references`):
        # the planner's before the contact, the measured pads in it.
        state = self.state(context)
        planner = pads = normals = None
        mode = False
        if _planner_enabled(state.phase):
            planner = (self._rows(self._plan_p, context),
                       self._rows(self._plan_v, context),
                       self._rows(self._plan_n, context))
        elif state.phase == Phase.CONTACT:
            pads = self._rows(self._pads, context)
            normals = self._rows(self._normals, context)
            mode = self._mode_on(context)
        refs = phases.pad_references(state, context.get_time(), mode,
                                     planner, pads, normals, self._p)
        value.set_value(np.array(refs).reshape(3, 6))

    def _calc_pads(self, context, output: BasicVector, which: int) -> None:
        output.SetFromVector(self._refs.Eval(context)[which])

    def _calc_object(self, context, output: BasicVector) -> None:
        state, timeline, plain = self._unpacked.Eval(context)
        if plain:                     # (every control step in contact)
            output.SetFromVector(object_state(
                timeline, context.get_time() - state.t_switch))
            return
        # The measured pads only where the reference is their midpoint.
        pads = (self._pads.Eval(context)
                if math.isnan(state.t_switch) or not math.isnan(state.t_exit)
                else None)
        output.SetFromVector(phases.object_reference(
            state, context.get_time(), pads, self._p, timeline=timeline))

    def _calc_decision(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, phases.decision_override(
            context.get_discrete_state(self._phase).GetAtIndex(0),
            self._decision.Eval(context)[0], self._p))

    # -- read-outs ---------------------------------------------------------
    def _time(self, context, name) -> float:
        return float(self._value(context)[1 + _TIMES.index(name)])

    def switch_time(self, context) -> float:
        """The time of the first switch to contact (NaN if none)."""
        return self._time(context, "t_switch")

    def close_time(self, context) -> float:
        return self._time(context, "t_close")

    def release_time(self, context) -> float:
        """The time of the commanded release (NaN if none)."""
        return self._time(context, "t_release")

    def carry_shift(self, context) -> float:
        """How much later than carry_delay_s the carry starts, s (inf:
        the load is not measured carried yet; `phases.carry_shift`)."""
        return phases.carry_shift(self.state(context), self._p)

    def carried_time(self, context) -> float:
        """When the load was first measured carried (NaN if not)."""
        return self._time(context, "t_carried")

    def reentry_time(self, context) -> float:
        """The time of the last re-entry into contact (NaN if none)."""
        return self._time(context, "t_reentry")

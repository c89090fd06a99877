"""`PhaseSupervisor`: the hand-over's phases (`drake_handover.phases`) as a
LeafSystem.  The phase machine, the closing references for u2, the object
trajectory for u1 and the release override are the pure functions of
`phases`; this wrapper keeps their state and evaluates them at 1 kHz.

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
  desired_pad_normals (6)   -> CentralizedIk (`phases.pad_references`)
  desired_object_state (9)  [p, v, a] of the object centre -> contact ctrl
                            (`phases.object_reference`)
  decision (1)              -> selector (`phases.decision_override`)
  phase (1)                 `phases.Phase`: 0 approach, 1 closing,
                            2 contact, 3 retreat
Discrete state (one group each, NaN until set): phase, t_near, t_slow,
  t_close, t_switch, t_release, t_exit, t_reclose, t_reentry (s), p0 (3, m),
  p_reentry (3, m), pads_release, normals_release, pads_exit, normals_exit
  (6 each, m), reclose_depth (2, m) -- the fields of
  `phases.SupervisorState` (the safe exit: its module doc).

Layer: systems.  numpy, pydrake and `phases` only.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_handover import phases
from drake_handover.phases import (Phase, PhaseParams,  # noqa: F401
                                   SupervisorInputs, SupervisorState)

_TIMES = ("t_near", "t_slow", "t_close", "t_switch", "t_release", "t_exit",
          "t_reclose", "t_reentry")
# The vector fields of SupervisorState and their shapes.
_VECTORS = {"p0": (3,), "p_reentry": (3,), "pads_release": (2, 3),
            "normals_release": (2, 3), "pads_exit": (2, 3),
            "normals_exit": (2, 3), "reclose_depth": (2,)}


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
        self._phase = self.DeclareDiscreteState([float(Phase.APPROACH)])
        self._times = {name: self.DeclareDiscreteState([np.nan])
                       for name in _TIMES}
        self._vectors = {
            name: self.DeclareDiscreteState(np.full(int(np.prod(shape)),
                                                    np.nan))
            for name, shape in _VECTORS.items()}
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0,
                                                self._update)
        # The three pad references come from one phases.pad_references
        # call per context change, shared by the three outputs.
        self._refs = self.DeclareCacheEntry(
            "pad references", ValueProducer(
                allocate=AbstractValue.Make(np.zeros((3, 6))).Clone,
                calc=self._calc_references))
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
            "phase", 1,
            lambda c, o: o.SetAtIndex(0, self._value(c, self._phase)[0]),
            prerequisites_of_calc={self.discrete_state_ticket(self._phase)})

    @property
    def params(self) -> PhaseParams:
        return self._p

    # -- state <-> phases.SupervisorState ---------------------------------
    @staticmethod
    def _value(context, index) -> np.ndarray:
        return context.get_discrete_state(index).get_value()

    def state(self, context) -> SupervisorState:
        """The supervisor's state in `context`."""
        v = lambda index: self._value(context, index)  # noqa: E731
        return SupervisorState(
            phase=Phase(int(v(self._phase)[0])),
            **{name: float(v(i)[0]) for name, i in self._times.items()},
            **{name: np.array(v(i)).reshape(_VECTORS[name])
               for name, i in self._vectors.items()})

    def _store(self, s: SupervisorState, discrete_state) -> None:
        discrete_state.set_value(self._phase, [float(s.phase)])
        for name, i in self._times.items():
            discrete_state.set_value(i, [getattr(s, name)])
        for name, i in self._vectors.items():
            discrete_state.set_value(i, getattr(s, name).reshape(-1))

    def _rows(self, port, context) -> np.ndarray:
        return np.asarray(port.Eval(context)).reshape(2, 3)

    def _mode_on(self, context) -> bool:
        return self._mode.Eval(context)[0] > 0.5

    # -- the phase machine (1 kHz) --------------------------------------
    def _update(self, context, discrete_state) -> None:
        inputs = SupervisorInputs(
            t=context.get_time(), mode=self._mode_on(context),
            pads=self._rows(self._pads, context),
            pad_normals=self._rows(self._normals, context),
            grabs=self._rows(self._grabs, context),
            object_velocity=np.asarray(self._object.Eval(context))[3:],
            mean_relative=self._rows(self._mean_rel, context),
            planner_normals=self._rows(self._plan_n, context))
        self._store(phases.step(self.state(context), inputs, self._p),
                    discrete_state)

    # -- outputs ----------------------------------------------------------
    def _calc_references(self, context, value) -> None:
        planner = tuple(self._rows(port, context) for port in
                        (self._plan_p, self._plan_v, self._plan_n))
        refs = phases.pad_references(
            self.state(context), context.get_time(), self._mode_on(context),
            planner, self._rows(self._pads, context),
            self._rows(self._normals, context), self._p)
        value.set_value(np.array([r.reshape(-1) for r in refs]))

    def _calc_pads(self, context, output: BasicVector, which: int) -> None:
        output.SetFromVector(self._refs.Eval(context)[which])

    def _calc_object(self, context, output: BasicVector) -> None:
        output.SetFromVector(phases.object_reference(
            self.state(context), context.get_time(),
            self._rows(self._pads, context), self._p))

    def _calc_decision(self, context, output: BasicVector) -> None:
        phase = Phase(int(self._value(context, self._phase)[0]))
        output.SetAtIndex(0, phases.decision_override(
            phase, self._decision.Eval(context)[0], self._p))

    # -- read-outs ---------------------------------------------------------
    def switch_time(self, context) -> float:
        """The time of the first switch to contact (NaN if none)."""
        return float(self._value(context, self._times["t_switch"])[0])

    def close_time(self, context) -> float:
        return float(self._value(context, self._times["t_close"])[0])

    def release_time(self, context) -> float:
        """The time of the commanded release (NaN if none)."""
        return float(self._value(context, self._times["t_release"])[0])

    def reentry_time(self, context) -> float:
        """The time of the last re-entry into contact (NaN if none)."""
        return float(self._value(context, self._times["t_reentry"])[0])

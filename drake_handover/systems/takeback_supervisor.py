"""`TakebackSupervisor`: the take-back's phases as a LeafSystem, a thin
wrapper of `drake_handover.planning.takeback_phases` (the logic and its rules are
documented there).

Ports
  inputs   support_probability (1) P(robots' share <= f), support.py
           eq. (2); support_share (1) the raw fused share; engaged (1) the
           person has taken hold (timer baseline only); mode (1) the
           contact/free selector's; pad_probabilities (2) per-pad P of
           eq. (8), d = 3
  outputs  phase (1, takeback_phases.Phase), blend (1, alpha), opening
           (2: out along the normals, lift; m), decision (1, for the
           selector), release_time (1, NaN before)
  discrete state: `progress`, its places PROGRESS [phase,
    t_release, t_exit, t_engaged, rule_mode, rule_since, rule_count, armed]
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pydrake.systems.framework import LeafSystem

from drake_handover.confidence import rules
from drake_handover.control.packing import packed_indices
from drake_handover.planning import takeback_phases as tp

#: The places in the `progress` state.
PROGRESS, PROGRESS_SIZE = packed_indices((
    "phase", "t_release", "t_exit", "t_engaged", "rule_mode", "rule_since",
    "rule_count", "armed"))


class TakebackSupervisor(LeafSystem):
    def __init__(self, params: tp.TakebackPhaseParams, period: float = 0.001):
        super().__init__()
        self._params = params
        self._initial = tp.initial_state(params)
        self._inputs = {name: self.DeclareVectorInputPort(name, size)
                        for name, size in (("support_probability", 1),
                                           ("support_share", 1),
                                           ("engaged", 1), ("mode", 1),
                                           ("pad_probabilities", 2))}
        self._state_index = self.DeclareDiscreteState(
            self._pack(self._initial))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        timed = {self.time_ticket(),
                 self.discrete_state_ticket(self._state_index)}
        self.DeclareVectorOutputPort(
            "phase", 1, lambda c, o: o.SetFromVector(
                [self.state(c).phase]), prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort(
            "blend", 1, lambda c, o: o.SetFromVector(
                [tp.blend(params, self.state(c), c.get_time())]),
            prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort(
            "opening", 2, lambda c, o: o.SetFromVector(
                tp.opening(params, self.state(c), c.get_time())),
            prerequisites_of_calc=timed)
        self.DeclareVectorOutputPort("decision", 1, self._calc_decision)
        self.DeclareVectorOutputPort(
            "release_time", 1, lambda c, o: o.SetFromVector(
                [self.state(c).t_release]), prerequisites_of_calc=timed)

    @property
    def params(self) -> tp.TakebackPhaseParams:
        return self._params

    @staticmethod
    def _pack(s: tp.TakebackState) -> np.ndarray:
        x = np.empty(PROGRESS_SIZE)
        for name, value in (("phase", float(s.phase)),
                            ("t_release", s.t_release), ("t_exit", s.t_exit),
                            ("t_engaged", s.t_engaged),
                            ("rule_mode", float(s.rule.mode[0])),
                            ("rule_since", float(s.rule.since[0])),
                            ("rule_count", float(s.rule.count[0])),
                            ("armed", float(s.armed))):
            x[PROGRESS[name]] = value
        return x

    def state(self, context) -> tp.TakebackState:
        """This context's `takeback_phases.TakebackState`."""
        x = context.get_discrete_state(self._state_index).get_value()
        v = {name: x[i] for name, i in PROGRESS.items()}
        rule = replace(self._initial.rule,
                       mode=np.array([int(v["rule_mode"])], dtype=np.int64),
                       since=np.array([v["rule_since"]]),
                       count=np.array([int(v["rule_count"])], dtype=np.int64))
        return tp.TakebackState(phase=tp.Phase(int(v["phase"])),
                                t_release=v["t_release"], t_exit=v["t_exit"],
                                t_engaged=v["t_engaged"], rule=rule,
                                armed=bool(v["armed"] > 0.5))

    def _value(self, context, name) -> float:
        return float(self._inputs[name].Eval(context)[0])

    def _update(self, context, discrete_state):
        new = tp.step(self._params, self.state(context), context.get_time(),
                      probability=self._value(context, "support_probability"),
                      share=self._value(context, "support_share"),
                      engaged=self._value(context, "engaged") > 0.5,
                      mode=(rules.CONTACT if self._value(context, "mode") > 0.5
                            else rules.FREE))
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(
            self._pack(new))

    def _calc_decision(self, context, output):
        output.SetFromVector([tp.decision(
            self._params, self.state(context), context.get_time(),
            self._inputs["pad_probabilities"].Eval(context))])

    def release_time(self, context) -> float:
        return float(self.state(context).t_release)

    def exit_time(self, context) -> float:
        return float(self.state(context).t_exit)

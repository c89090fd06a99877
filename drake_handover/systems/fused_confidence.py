"""`FusedConfidence`: the value the confidence selector decides on, from
the mocap window's per-pad P_i and the arms' per-pad normal forces
(the rules are confidence/fusion.py's).

`method` (rule.evidence):
  fused                P_i = expit(clip(logit P_i) + log LR_f(f_n,i)),
                       P = min_i (P_i of the rule's own short window);
  observer_hysteresis  P = 1 while both pads push (two levels, hysteresis),
                       else 0;
  observer_cusum       P = 1 from when both pads' upper CUSUMs pass h until
                       one pad's lower CUSUM does, else 0.
The selector (eq. 9 with hysteresis) enters contact at P > delta_p and
leaves at P <= delta_p_exit, so every rule's entry and exit go through it.

The force is evidence only where it can be a grasp: while the pads close
onto the faces (the supervisor's CLOSING) or hold the box (CONTACT).  In
the approach and the retreat a force on a pad is not a grasp (the arms'
start transient, a bump on the way in): the forces read as NaN there (no
evidence: the fused P is the mocap's, the observer rules keep their
state).

Ports
  inputs   probabilities (2) the mocap's P_i; normal_forces (2) N; phase
           (1) the supervisor's Phase
  outputs  probability (1) min_i of the fused P_i (or the observer rule's
           0/1); probabilities (2)
  discrete state: [latched, up_0, up_1, down_0, down_1] (5); the outputs (3)

Layer: systems.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from pydrake.systems.framework import LeafSystem

from drake_handover.confidence import fusion
from drake_handover.planning.phases import Phase

#: The rules this block runs: every `fusion.EVIDENCE` but the mocap alone.
METHODS = fusion.EVIDENCE[1:]


@dataclass(frozen=True)
class FusionParams:
    """The rule's numbers: scenario.RuleConfig's fields of the same
    meaning (their defaults and units are there; `from_rule`)."""
    method: str
    contact_force: float
    noise: float
    cap_contact: float
    cap_open: float
    mocap_cap: float
    mocap_floor: float
    force_on: float
    force_off: float
    cusum_threshold: float

    @classmethod
    def from_rule(cls, rule) -> "FusionParams":
        return cls(method=rule.evidence, contact_force=rule.contact_force_n,
                   noise=rule.force_noise_n, cap_contact=rule.evidence_cap,
                   cap_open=rule.evidence_floor, mocap_cap=rule.mocap_cap,
                   mocap_floor=rule.mocap_floor,
                   force_on=rule.force_on_n,
                   force_off=rule.force_off_n,
                   cusum_threshold=rule.cusum_threshold)


def fusion_step(params: FusionParams, memory, probabilities, forces):
    """One tick: (memory', outputs) with memory [latched, up_0, up_1,
    down_0, down_1] and outputs [P, P_0, P_1] (module doc)."""
    p = params
    latched, ups, downs = memory[0] > 0.5, list(memory[1:3]), \
        list(memory[3:5])
    if p.method == "fused":
        pads = [fusion.expit(fusion.fused_log_odds(
            pm, f, p.contact_force, p.noise, p.cap_contact, p.cap_open,
            p.mocap_cap, p.mocap_floor))
            for pm, f in zip(probabilities, forces)]
        return memory, [min(pads)] + pads
    if p.method == "observer_hysteresis":
        latched = fusion.hysteresis_step(latched, forces, p.force_on,
                                         p.force_off)
        pads = [float(f > p.force_on) for f in forces]
    else:
        for i, f in enumerate(forces):
            ups[i], downs[i] = fusion.cusum_step(ups[i], downs[i], f,
                                                 p.contact_force, p.noise)
        h = p.cusum_threshold
        if not latched and all(u > h for u in ups):
            latched, downs = True, [0.0, 0.0]
        elif latched and any(d > h for d in downs):
            latched, ups = False, [0.0, 0.0]
        pads = [float(u > h) for u in ups]
    return ([float(latched)] + ups + downs, [float(latched)] + pads)


def _pads_may_touch(phase: float) -> bool:
    """The pads close onto the faces (CLOSING) or hold the box (CONTACT)."""
    return round(phase) in (int(Phase.CLOSING), int(Phase.CONTACT))


class FusedConfidence(LeafSystem):
    """See the module doc; ticks every `period` (the mocap's)."""

    def __init__(self, params: FusionParams, period: float):
        super().__init__()
        if params.method not in METHODS:
            raise ValueError(f"FusedConfidence: method {params.method!r}; "
                             f"allowed: {', '.join(METHODS)}")
        self._params = params
        self._p_in = self.DeclareVectorInputPort("probabilities", 2)
        self._f_in = self.DeclareVectorInputPort("normal_forces", 2)
        self._phase_in = self.DeclareVectorInputPort("phase", 1)
        self._mem = self.DeclareDiscreteState(5)
        self._out = self.DeclareDiscreteState(3)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        ticket = {self.discrete_state_ticket(self._out)}
        self.DeclareVectorOutputPort(
            "probability", 1, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._out).value()[:1]),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "probabilities", 2, lambda c, o: o.SetFromVector(
                c.get_discrete_state(self._out).value()[1:]),
            prerequisites_of_calc=ticket)

    @property
    def params(self) -> FusionParams:
        return self._params

    def _update(self, context, discrete_state):
        memory = context.get_discrete_state(self._mem).value().tolist()
        forces = self._f_in.Eval(context).tolist()
        if not _pads_may_touch(self._phase_in.Eval(context)[0]):
            forces = [math.nan, math.nan]
        memory, out = fusion_step(self._params, memory,
                                  self._p_in.Eval(context).tolist(), forces)
        discrete_state.set_value(self._mem, np.asarray(memory))
        discrete_state.set_value(self._out, np.asarray(out))

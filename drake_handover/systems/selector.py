"""Hybrid control selectors: the confidence rule of eq. (9) and three baselines.

Thin LeafSystems around the pure rules of `drake_handover.confidence.rules` (where the
rules, the hysteresis of eq. (9) and the minimum dwell are stated).  Every
selector has the same interface, so that a scenario can swap the rule
without rewiring the diagram:

- inputs ``u_free`` (size n, the free-space law u2 of eq. (2b)/(9b)) and
  ``u_contact`` (size n, the contact law u1 of eq. (2a)/(9a)), plus ONE
  decision input (``probability`` for `HybridSelector`, ``measured_distance``
  for the baselines), both outputs of `ConfidenceEstimator`;
- outputs ``control`` (u_contact in contact mode, else u_free; direct
  feedthrough of the two u inputs only), ``mode`` (`rules.FREE` = 0,
  `rules.CONTACT` = 1) and ``port_selector`` (the mode as the input of a
  Drake `PortSwitch`: `add_control_switch` makes ``control`` in C++, so
  that the plant's every step reads it without a Python call);
- a periodic discrete update that calls `rules.step`, and a transition log
  kept IN THE STATE (time, from, to, decision value), read back with
  `transitions(context)`.

State: one discrete group per quantity of `rules.RuleState` that the rule
uses (mode, since, count; debounce: inside, outside; moving average: ring,
slot, filled), and the log.  The thresholds (delta_p, delta_p_exit; delta)
and the dwell are Drake numeric parameters (changeable in a context, e.g.
by a Meshcat slider: `HybridSelector.set_thresholds`).

Timing.  The selector is meant to run at the sensor period with the same
offset as `NoisySensor` and `ConfidenceEstimator`.  Drake computes all the
discrete updates of one tick from the state *before* the tick, so the
pipeline is a clean shift register: the sample taken at tick k (true value at
t_k plus noise) enters the estimator's window at tick k+1, and the selector
acts on it at tick k+2; the new mode drives ``control`` over
[t_{k+2}, t_{k+3}).  That is 2 sample periods (2 ms in the 1-D example) of
pure, deterministic latency, and it needs no event ordering tricks.
`drake_handover.studies.montecarlo` reproduces exactly this pipeline.  A transition
is logged at the tick time at which the mode changes.
"""

from __future__ import annotations

import numpy as np

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (BasicVector, DiagramBuilder,
                                       InputPortIndex, LeafSystem, OutputPort)
from pydrake.systems.primitives import PortSwitch

from drake_handover.confidence import rules
from drake_handover.control.packing import packed_indices
from drake_handover.errors import fail
from drake_handover.confidence.rules import CONTACT, FREE, RuleParams  # noqa: F401

# Default number of transitions the state log can hold (the count is always
# exact; only the entries beyond the capacity are dropped).
DEFAULT_LOG_CAPACITY = 4096
# Entries per log row: time, from, to, decision value.
_ROW = 4
# The RuleState fields each rule keeps (besides mode, since, count).
_MEMORY = {"confidence": (), "threshold": (),
           "debounce": ("inside", "outside"),
           "moving_average": ("ring", "slot", "filled")}
_INT_FIELDS = ("mode", "count", "inside", "outside", "slot", "filled")
# The `PortSwitch` inputs of `add_control_switch` (its input 0 is the
# port selector), by mode: FREE -> u_free, CONTACT -> u_contact.
_SWITCH_INPUTS = (InputPortIndex(1), InputPortIndex(2))


def _check(name: str, value, ok: bool, allowed: str) -> None:
    if not ok:
        fail(name, value, allowed)


class _SelectorBase(LeafSystem):
    """Shared ports, named state, transition log and the call of
    `rules.step` of every selector."""

    # The name of the decision input port (and of the logged value).
    decision_name = "probability"

    def __init__(self, size: int, period: float, offset: float,
                 rule: RuleParams, parameters: list[float],
                 log_capacity: int):
        super().__init__()
        _check("size", size, isinstance(size, int) and size >= 1, ">= 1")
        _check("period", period, period > 0, "> 0")
        _check("offset", offset, offset >= 0, ">= 0")
        _check("log_capacity", log_capacity,
               isinstance(log_capacity, int) and log_capacity >= 1, ">= 1")
        self._size = size
        self._period = float(period)
        self._capacity = log_capacity
        self._rule = rule
        self._u_free = self.DeclareVectorInputPort("u_free", size)
        self._u_contact = self.DeclareVectorInputPort("u_contact", size)
        self._decision = self.DeclareVectorInputPort(self.decision_name, 1)
        self._param = self.DeclareNumericParameter(BasicVector(parameters))
        initial = self._initial = rules.initial_state(rule, 1)
        self._fields = ("mode", "since", "count") + _MEMORY[rule.kind]
        self._groups = {name: self.DeclareDiscreteState(
            np.asarray(getattr(initial, name), dtype=float).ravel())
            for name in self._fields}
        self._log = self.DeclareDiscreteState(
            np.full(_ROW * log_capacity, np.nan))
        self._mode_group = self._groups["mode"]
        mode_ticket = self.discrete_state_ticket(self._mode_group)
        self.DeclareVectorOutputPort(
            "control", size, self._calc_control,
            prerequisites_of_calc={
                mode_ticket,
                self.input_port_ticket(self._u_free.get_index()),
                self.input_port_ticket(self._u_contact.get_index())})
        # The mode group itself, in C++ (no Python call per tick).
        self.DeclareStateOutputPort("mode", self._mode_group)
        self.DeclareAbstractOutputPort(
            "port_selector", lambda: AbstractValue.Make(_SWITCH_INPUTS[0]),
            self._calc_port_selector, prerequisites_of_calc={mode_ticket})
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)

    # ---- subclass hook --------------------------------------------------
    def _rule_params(self, params: np.ndarray) -> RuleParams:
        """The rule with this context's numeric parameters."""
        raise NotImplementedError

    # ---- state ----------------------------------------------------------
    def _group(self, context, name: str) -> np.ndarray:
        return context.get_discrete_state(self._groups[name]).get_value()

    def _state(self, context) -> rules.RuleState:
        """This context's `rules.RuleState` (n = 1)."""
        initial = self._initial
        values = {}
        for name in self._fields:
            v = np.array(self._group(context, name))
            if name in _INT_FIELDS:
                v = v.astype(np.int64)
            values[name] = v.reshape(getattr(initial, name).shape)
        return rules.RuleState(**{**initial.__dict__, **values})

    # ---- calc methods ---------------------------------------------------
    def _calc_control(self, context, output):
        if self._group(context, "mode")[0] > 0.5:
            output.SetFromVector(self._u_contact.Eval(context))
        else:
            output.SetFromVector(self._u_free.Eval(context))

    def _calc_port_selector(self, context, output):
        output.set_value(_SWITCH_INPUTS[int(context.get_discrete_state(
            self._mode_group).GetAtIndex(0) > 0.5)])

    def _update(self, context, discrete_state):
        params = context.get_numeric_parameter(self._param).get_value()
        value = float(self._decision.Eval(context)[0])
        t = context.get_time()
        if self._rule.kind == "confidence":
            self._update_confidence(context, discrete_state, params, value, t)
            return
        state = self._state(context)
        new, switched = rules.step(self._rule_params(params), state, t,
                                   np.array([value]))
        if switched[0]:
            count = int(state.count[0])
            if count < self._capacity:
                log = discrete_state.get_mutable_vector(self._log)
                row = (t, int(state.mode[0]), int(new.mode[0]), value)
                for j, entry in enumerate(row):
                    log.SetAtIndex(_ROW * count + j, entry)
        for name in self._fields:
            discrete_state.get_mutable_vector(self._groups[name]).SetFromVector(
                np.asarray(getattr(new, name), dtype=float).ravel())

    def _update_confidence(self, context, discrete_state, params, value,
                           t) -> None:
        """The confidence rule's tick in plain floats
        (`rules.step_confidence_scalar`, tested equal to `rules.step`):
        the state groups are written only on a switch (Drake starts the
        update from the current state)."""
        mode = int(context.get_discrete_state(
            self._mode_group).GetAtIndex(0))
        since = context.get_discrete_state(
            self._groups["since"]).GetAtIndex(0)
        new = rules.step_confidence_scalar(mode, since, t, value,
                                           float(params[_C["entry_threshold"]]),
                                           float(params[_C["exit_threshold"]]),
                                           float(params[_C["min_dwell_s"]]))
        if new == mode:
            return
        count = int(self._group(context, "count")[0])
        if count < self._capacity:
            log = discrete_state.get_mutable_vector(self._log)
            for j, entry in enumerate((t, mode, new, value)):
                log.SetAtIndex(_ROW * count + j, entry)
        for name, v in (("mode", new), ("since", t), ("count", count + 1)):
            discrete_state.get_mutable_vector(self._groups[name]).SetAtIndex(
                0, float(v))

    # ---- public accessors -----------------------------------------------
    def decision_input(self):
        """The input port the rule decides on (`decision_name`)."""
        return self._decision

    @property
    def period(self) -> float:
        return self._period

    def mode(self, context) -> int:
        """The current mode (FREE or CONTACT) in this system's context."""
        return int(self._group(context, "mode")[0] > 0.5)

    def switch_count(self, context) -> int:
        """The number of transitions so far (exact, even past the log capacity)."""
        return int(self._group(context, "count")[0])

    def log_overflowed(self, context) -> bool:
        """True if more transitions happened than the log can hold."""
        return self.switch_count(context) > self._capacity

    def transitions(self, context) -> list[dict]:
        """Every logged transition: dicts with time_s, from, to and the
        decision value under `decision_name`."""
        n = min(self.switch_count(context), self._capacity)
        log = context.get_discrete_state(self._log).get_value()[:_ROW * n]
        rows = np.asarray(log).reshape(n, _ROW)
        return [{"time_s": float(r[0]), "from": int(r[1]), "to": int(r[2]),
                 self.decision_name: float(r[3])} for r in rows]


#: The places in HybridSelector's numeric parameter.
_C, _ = packed_indices(("entry_threshold", "exit_threshold", "min_dwell_s"))
#: The places in the distance selectors' numeric parameter.
_D, _ = packed_indices(("delta", "min_dwell_s"))


class HybridSelector(_SelectorBase):
    """Eq. (9) with hysteresis and minimum dwell (`rules.confidence_want`).

    Enter contact (u_contact = u1) when P > entry_threshold (delta_p); leave
    it when P <= exit_threshold (delta_p_exit).  exit_threshold ==
    entry_threshold is the paper's rule exactly.  Numeric parameter:
    [entry_threshold, exit_threshold, min_dwell_s].
    """

    decision_name = "probability"

    def __init__(self, size: int, period: float, entry_threshold: float,
                 exit_threshold: float | None = None, min_dwell_s: float = 0.0,
                 offset: float = 0.0, log_capacity: int = DEFAULT_LOG_CAPACITY):
        rule = RuleParams("confidence", entry_threshold=entry_threshold,
                          exit_threshold=exit_threshold,
                          min_dwell_s=min_dwell_s)
        super().__init__(size, period, offset, rule,
                         [rule.entry_threshold, rule.exit_threshold,
                          rule.min_dwell_s], log_capacity)

    @classmethod
    def forced(cls, size: int, period: float) -> "HybridSelector":
        """The selector of a forced switch: its decision input a 0/1 step
        (1: contact), entered and left halfway."""
        return cls(size, period, entry_threshold=0.5)

    def _rule_params(self, params):
        rule = self._rule
        entry, exit, dwell = (params[_C["entry_threshold"]],
                              params[_C["exit_threshold"]],
                              params[_C["min_dwell_s"]])
        if (entry, exit, dwell) != (
                rule.entry_threshold, rule.exit_threshold, rule.min_dwell_s):
            rule = RuleParams("confidence", entry_threshold=float(entry),
                              exit_threshold=float(exit),
                              min_dwell_s=float(dwell))
        return rule

    def entry_threshold(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(
            _C["entry_threshold"]))

    def exit_threshold(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(
            _C["exit_threshold"]))

    def set_thresholds(self, context, entry_threshold: float | None = None,
                       exit_threshold: float | None = None) -> None:
        """Change delta_p and/or delta_p_exit in `context` (e.g. from a
        slider).  A new entry below the current exit threshold pulls the
        exit threshold down with it unless an exit is given."""
        entry = (self.entry_threshold(context) if entry_threshold is None
                 else float(entry_threshold))
        if exit_threshold is None:
            exit = min(self.exit_threshold(context), entry)
        else:
            exit = float(exit_threshold)
        rules.check_thresholds(entry, exit)
        p = context.get_mutable_numeric_parameter(self._param)
        p.SetAtIndex(_C["entry_threshold"], entry)
        p.SetAtIndex(_C["exit_threshold"], exit)


class _DistanceSelector(_SelectorBase):
    """Baselines deciding on ``measured_distance``; parameter [delta, dwell]."""

    decision_name = "measured_distance"

    def __init__(self, size, period, kind, delta, samples, min_dwell_s,
                 offset, log_capacity):
        rule = RuleParams(kind, delta=delta, samples=samples,
                          min_dwell_s=min_dwell_s)
        super().__init__(size, period, offset, rule,
                         [rule.delta, rule.min_dwell_s], log_capacity)

    def _rule_params(self, params):
        rule = self._rule
        delta, dwell = params[_D["delta"]], params[_D["min_dwell_s"]]
        if (delta, dwell) != (rule.delta, rule.min_dwell_s):
            rule = RuleParams(rule.kind, delta=float(delta),
                              samples=rule.samples, min_dwell_s=float(dwell))
        return rule

    def delta(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(
            _D["delta"]))


class ThresholdSelector(_DistanceSelector):
    """Eq. (2): u_contact iff the latest measured distance <= delta."""

    def __init__(self, size: int, period: float, delta: float,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        super().__init__(size, period, "threshold", delta, 1, min_dwell_s,
                         offset, log_capacity)


class DebounceSelector(_DistanceSelector):
    """Enter after N consecutive ticks within delta, leave after N
    consecutive ticks outside it.  State groups: inside, outside."""

    def __init__(self, size: int, period: float, delta: float, samples: int,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        super().__init__(size, period, "debounce", delta, samples,
                         min_dwell_s, offset, log_capacity)


class MovingAverageSelector(_DistanceSelector):
    """Contact iff the mean of the last N measured distances <= delta (free
    until N have been seen).  State groups: ring (N), slot, filled."""

    def __init__(self, size: int, period: float, delta: float, samples: int,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        super().__init__(size, period, "moving_average", delta, samples,
                         min_dwell_s, offset, log_capacity)


def add_control_switch(builder: DiagramBuilder, selector: _SelectorBase,
                       u_free: OutputPort, u_contact: OutputPort,
                       name: str = "control_switch") -> OutputPort:
    """The selector's ``control`` as a Drake `PortSwitch` (C++) driven by
    its ``port_selector``: u_contact in contact mode, else u_free, the
    same vector, evaluating only the selected input.  Returns the
    switch's output."""
    switch = builder.AddNamedSystem(name, PortSwitch(u_free.size()))
    ports = (switch.DeclareInputPort("u_free"),
             switch.DeclareInputPort("u_contact"))
    assert tuple(p.get_index() for p in ports) == _SWITCH_INPUTS
    builder.Connect(selector.GetOutputPort("port_selector"),
                    switch.get_port_selector_input_port())
    builder.Connect(u_free, ports[0])
    builder.Connect(u_contact, ports[1])
    return switch.get_output_port()


def make_selector(rule, size: int, period: float, delta: float,
                  offset: float = 0.0,
                  log_capacity: int = DEFAULT_LOG_CAPACITY) -> _SelectorBase:
    """The selector a `scenario.RuleConfig` asks for.

    rule.selector: "confidence" -> HybridSelector(entry/exit thresholds),
    "threshold" -> ThresholdSelector, "debounce" -> DebounceSelector
    (rule.debounce_samples), "moving_average" -> MovingAverageSelector
    (rule.moving_average_samples); every one honours rule.min_dwell_s.
    `delta` is the contact distance (scenario.confidence.delta).
    """
    common = dict(min_dwell_s=rule.min_dwell_s, offset=offset,
                  log_capacity=log_capacity)
    if rule.selector == "confidence":
        return HybridSelector(size, period, rule.entry_threshold,
                              rule.exit_threshold, **common)
    if rule.selector == "threshold":
        return ThresholdSelector(size, period, delta, **common)
    if rule.selector == "debounce":
        return DebounceSelector(size, period, delta, rule.debounce_samples,
                                **common)
    if rule.selector == "moving_average":
        return MovingAverageSelector(size, period, delta,
                                     rule.moving_average_samples, **common)
    fail("rule.selector", rule.selector,
         ", ".join(repr(k) for k in rules.KINDS))

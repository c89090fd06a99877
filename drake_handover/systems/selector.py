"""Hybrid control selectors: the confidence rule of eq. (9) and three baselines.

Every selector has the same interface, so that a scenario can swap the rule
without rewiring the diagram:

- inputs ``u_free`` (size n, the free-space law u2 of eq. (2b)/(9b)) and
  ``u_contact`` (size n, the contact law u1 of eq. (2a)/(9a)), plus ONE
  decision input (``probability`` for `HybridSelector`, ``measured_distance``
  for the baselines), both outputs of `ConfidenceEstimator`;
- outputs ``control`` (u_contact in contact mode, else u_free; direct
  feedthrough of the two u inputs only) and ``mode`` (0 free, 1 contact);
- a periodic discrete update that re-decides the mode, an optional minimum
  dwell time between switches, and a transition log kept IN THE STATE
  (time, from, to, decision value), read back with `transitions(context)`.

Rules (``v`` is the decision input at the tick):

- `HybridSelector`, eq. (9) as corrected by NOTES.md: enter contact when
  P > delta_p (entry threshold), leave it when P <= delta_p_exit (exit
  threshold).  The printed eq. (9) has the two cases swapped; we implement
  the text ("once P ~ 1 ... switch (2b) to (2a)").  With
  delta_p_exit = delta_p this is exactly the paper's rule (u1 iff P > delta_p);
  delta_p_exit < delta_p adds hysteresis.
- `ThresholdSelector`, eq. (2): contact iff the latest measured distance
  <= delta (NaN, i.e. no sample yet, means free).
- `DebounceSelector`: enter after N consecutive ticks with distance <= delta,
  leave after N consecutive ticks with distance > delta.
- `MovingAverageSelector`: contact iff the mean of the last N measured
  distances <= delta (free until N samples have been seen).

Minimum dwell: a switch is allowed only if at least ``min_dwell_s`` has
passed since the previous switch (the first switch is always allowed); the
rule's own memory (debounce counters, moving-average buffer) keeps running
while a switch is held back.

Timing.  The selector is meant to run at the sensor period with the same
offset as `NoisySensor` and `ConfidenceEstimator`.  Drake computes all the
discrete updates of one tick from the state *before* the tick, so the
pipeline is a clean shift register: the sample taken at tick k (true value at
t_k plus noise) enters the estimator's window at tick k+1, and the selector
acts on it at tick k+2; the new mode drives ``control`` over
[t_{k+2}, t_{k+3}).  That is 2 sample periods (2 ms in the 1-D example) of
pure, deterministic latency, like a real sensor-estimator-controller chain,
and it needs no event ordering tricks.  `drake_handover.montecarlo`
reproduces exactly this pipeline.  A transition is logged at the tick time at
which the mode changes.

The thresholds are Drake numeric parameters (changeable in a context, e.g.
by a Meshcat slider: `HybridSelector.set_thresholds`).
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.systems.framework import BasicVector, LeafSystem

FREE = 0
CONTACT = 1

# Layout of the core discrete-state group.
_MODE, _LAST_SWITCH, _COUNT = 0, 1, 2
_CORE = 3
# Floating-point slack when comparing elapsed time to the minimum dwell.
DWELL_EPS = 1e-9
# Default number of transitions the state log can hold (the count is always
# exact; only the entries beyond the capacity are dropped).
DEFAULT_LOG_CAPACITY = 4096


def _check(name: str, value: float, ok: bool, allowed: str) -> None:
    if not ok:
        raise ValueError(f"{name} = {value!r} is out of range; allowed: {allowed}")


class _SelectorBase(LeafSystem):
    """Shared ports, state, dwell and transition log of every selector."""

    # The name of the decision input port (and of the logged value).
    decision_name = "probability"

    def __init__(self, size: int, period: float, offset: float,
                 parameters: list[float], extra_state: list[float],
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
        self._u_free = self.DeclareVectorInputPort("u_free", size)
        self._u_contact = self.DeclareVectorInputPort("u_contact", size)
        self._decision = self.DeclareVectorInputPort(self.decision_name, 1)
        self._param = self.DeclareNumericParameter(BasicVector(parameters))
        self._core = self.DeclareDiscreteState(
            np.array([FREE, -math.inf, 0.0] + list(extra_state)))
        self._log = self.DeclareDiscreteState(np.full(4 * log_capacity, np.nan))
        core_ticket = self.discrete_state_ticket(self._core)
        self.DeclareVectorOutputPort(
            "control", size, self._calc_control,
            prerequisites_of_calc={
                core_ticket,
                self.input_port_ticket(self._u_free.get_index()),
                self.input_port_ticket(self._u_contact.get_index())})
        self.DeclareVectorOutputPort("mode", 1, self._calc_mode,
                                     prerequisites_of_calc={core_ticket})
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)

    # ---- subclass hooks -------------------------------------------------
    def _decide(self, mode: int, value: float, params: np.ndarray,
                extra: np.ndarray) -> tuple[int, np.ndarray]:
        """The rule: (wanted mode, new rule memory)."""
        raise NotImplementedError

    def _dwell_index(self) -> int:
        """Index of min_dwell_s in the numeric parameter vector."""
        raise NotImplementedError

    # ---- calc methods ---------------------------------------------------
    def _calc_control(self, context, output):
        if context.get_discrete_state(self._core).GetAtIndex(_MODE) > 0.5:
            output.SetFromVector(self._u_contact.Eval(context))
        else:
            output.SetFromVector(self._u_free.Eval(context))

    def _calc_mode(self, context, output):
        output.SetAtIndex(
            0, context.get_discrete_state(self._core).GetAtIndex(_MODE))

    def _update(self, context, discrete_state):
        core = context.get_discrete_state(self._core).CopyToVector()
        params = context.get_numeric_parameter(self._param).CopyToVector()
        value = float(self._decision.Eval(context)[0])
        t = context.get_time()
        mode = int(core[_MODE] > 0.5)
        want, extra = self._decide(mode, value, params, core[_CORE:])
        core[_CORE:] = extra
        dwell = params[self._dwell_index()]
        if want != mode and t - core[_LAST_SWITCH] >= dwell - DWELL_EPS:
            count = int(core[_COUNT])
            if count < self._capacity:
                log = discrete_state.get_mutable_vector(self._log)
                for j, entry in enumerate((t, mode, want, value)):
                    log.SetAtIndex(4 * count + j, entry)
            core[_MODE] = want
            core[_LAST_SWITCH] = t
            core[_COUNT] = count + 1
        discrete_state.get_mutable_vector(self._core).SetFromVector(core)

    # ---- public accessors -----------------------------------------------
    def decision_input(self):
        """The input port the rule decides on (`decision_name`)."""
        return self._decision

    @property
    def period(self) -> float:
        return self._period

    def mode(self, context) -> int:
        """The current mode (0 free, 1 contact) in this system's context."""
        return int(context.get_discrete_state(self._core).GetAtIndex(_MODE) > 0.5)

    def switch_count(self, context) -> int:
        """The number of transitions so far (exact, even past the log capacity)."""
        return int(context.get_discrete_state(self._core).GetAtIndex(_COUNT))

    def log_overflowed(self, context) -> bool:
        """True if more transitions happened than the log can hold."""
        return self.switch_count(context) > self._capacity

    def transitions(self, context) -> list[dict]:
        """Every logged transition: dicts with time_s, from, to and the
        decision value under `decision_name`."""
        n = min(self.switch_count(context), self._capacity)
        log = context.get_discrete_state(self._log).get_value()[:4 * n]
        rows = np.asarray(log).reshape(n, 4)
        return [{"time_s": float(r[0]), "from": int(r[1]), "to": int(r[2]),
                 self.decision_name: float(r[3])} for r in rows]

    def set_min_dwell(self, context, min_dwell_s: float) -> None:
        _check("min_dwell_s", min_dwell_s, min_dwell_s >= 0, ">= 0")
        context.get_mutable_numeric_parameter(self._param).SetAtIndex(
            self._dwell_index(), min_dwell_s)


class HybridSelector(_SelectorBase):
    """Eq. (9), corrected per NOTES.md, with hysteresis and minimum dwell.

    Enter contact (u_contact = u1) when P > entry_threshold (delta_p); leave
    it when P <= exit_threshold (delta_p_exit).  exit_threshold ==
    entry_threshold is the paper's rule exactly.  Numeric parameter:
    [entry_threshold, exit_threshold, min_dwell_s].
    """

    decision_name = "probability"

    def __init__(self, size: int, period: float, entry_threshold: float,
                 exit_threshold: float | None = None, min_dwell_s: float = 0.0,
                 offset: float = 0.0, log_capacity: int = DEFAULT_LOG_CAPACITY):
        if exit_threshold is None:
            exit_threshold = entry_threshold
        self._check_thresholds(entry_threshold, exit_threshold)
        _check("min_dwell_s", min_dwell_s, min_dwell_s >= 0, ">= 0")
        super().__init__(size, period, offset,
                         [entry_threshold, exit_threshold, min_dwell_s], [],
                         log_capacity)

    @staticmethod
    def _check_thresholds(entry: float, exit: float) -> None:
        _check("entry_threshold", entry, 0.0 < entry < 1.0, "(0, 1)")
        _check("exit_threshold", exit, 0.0 <= exit <= entry,
               f"[0, entry_threshold = {entry:g}]")

    def _dwell_index(self) -> int:
        return 2

    def _decide(self, mode, value, params, extra):
        entry, exit = params[0], params[1]
        if mode == FREE:
            return (CONTACT if value > entry else FREE), extra
        return (FREE if value <= exit else CONTACT), extra

    def entry_threshold(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(0))

    def exit_threshold(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(1))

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
        self._check_thresholds(entry, exit)
        p = context.get_mutable_numeric_parameter(self._param)
        p.SetAtIndex(0, entry)
        p.SetAtIndex(1, exit)


class _DistanceSelector(_SelectorBase):
    """Baselines deciding on ``measured_distance``; parameter [delta, dwell]."""

    decision_name = "measured_distance"

    def __init__(self, size, period, delta, min_dwell_s, offset, extra_state,
                 log_capacity):
        _check("delta", delta, delta > 0, "(0, inf)")
        _check("min_dwell_s", min_dwell_s, min_dwell_s >= 0, ">= 0")
        super().__init__(size, period, offset, [delta, min_dwell_s],
                         extra_state, log_capacity)

    def _dwell_index(self) -> int:
        return 1

    def delta(self, context) -> float:
        return float(context.get_numeric_parameter(self._param).GetAtIndex(0))

    def set_delta(self, context, delta: float) -> None:
        _check("delta", delta, delta > 0, "(0, inf)")
        context.get_mutable_numeric_parameter(self._param).SetAtIndex(0, delta)


class ThresholdSelector(_DistanceSelector):
    """Eq. (2): u_contact iff the latest measured distance <= delta."""

    def __init__(self, size: int, period: float, delta: float,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        super().__init__(size, period, delta, min_dwell_s, offset, [],
                         log_capacity)

    def _decide(self, mode, value, params, extra):
        return (CONTACT if value <= params[0] else FREE), extra


class DebounceSelector(_DistanceSelector):
    """Enter after N consecutive ticks within delta, leave after N
    consecutive ticks outside it.  State: [ticks inside, ticks outside]."""

    def __init__(self, size: int, period: float, delta: float, samples: int,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        _check("samples", samples, isinstance(samples, int) and samples >= 1,
               ">= 1")
        self._n = samples
        super().__init__(size, period, delta, min_dwell_s, offset, [0.0, 0.0],
                         log_capacity)

    def _decide(self, mode, value, params, extra):
        inside, outside = extra
        if math.isnan(value):
            inside = outside = 0.0
        elif value <= params[0]:
            inside, outside = inside + 1, 0.0
        else:
            inside, outside = 0.0, outside + 1
        if mode == FREE:
            want = CONTACT if inside >= self._n else FREE
        else:
            want = FREE if outside >= self._n else CONTACT
        return want, np.array([inside, outside])


class MovingAverageSelector(_DistanceSelector):
    """Contact iff the mean of the last N measured distances <= delta (free
    until N have been seen).  State: [ring buffer (N), next slot, filled]."""

    def __init__(self, size: int, period: float, delta: float, samples: int,
                 min_dwell_s: float = 0.0, offset: float = 0.0,
                 log_capacity: int = DEFAULT_LOG_CAPACITY):
        _check("samples", samples, isinstance(samples, int) and samples >= 1,
               ">= 1")
        self._n = samples
        super().__init__(size, period, delta, min_dwell_s, offset,
                         [0.0] * samples + [0.0, 0.0], log_capacity)

    def _decide(self, mode, value, params, extra):
        n = self._n
        extra = extra.copy()
        if not math.isnan(value):
            slot = int(extra[n])
            extra[slot] = value
            extra[n] = (slot + 1) % n
            extra[n + 1] = min(extra[n + 1] + 1, n)
        if extra[n + 1] < n:
            return FREE, extra
        # The buffer is short: summing it afresh cannot drift.
        mean = float(np.sum(extra[:n])) / n
        return (CONTACT if mean <= params[0] else FREE), extra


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
    raise ValueError(f"rule.selector = {rule.selector!r} is not allowed; "
                     "allowed: 'confidence', 'threshold', 'debounce', "
                     "'moving_average'")

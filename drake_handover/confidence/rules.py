"""The selector rules as pure numerics, vectorised over n independent runs.

One tick of every rule is `step(params, state, t, value) -> (state, switched)`:
a pure function (it never modifies its arguments) of the rule's parameters,
its state (`RuleState`, named numpy arrays of length n) and the decision
value v (n,) at tick time t.  The same function drives the Drake selectors
(`systems/selector.py`, n = 1) and the vectorised Monte Carlo
(`montecarlo.simulate_1d`, n = seeds).  Modes: `FREE` = 0 (u2, eq. (2b)/(9b)),
`CONTACT` = 1 (u1, eq. (2a)/(9a)).

Rules (what mode each one wants; v is the decision value):

- ``confidence``, eq. (9) as the text reads it (the printed cases are
  swapped; docs/paper_reading.md): v = P of eq. (8); from FREE enter CONTACT
  when P > delta_p (entry_threshold), from CONTACT leave when
  P <= delta_p_exit (exit_threshold).  exit == entry is the paper's rule
  exactly (CONTACT iff P > delta_p); exit < entry adds hysteresis.
- ``threshold``, eq. (2): v = the latest measured distance; CONTACT iff
  v <= delta (NaN, no sample yet, wants FREE).
- ``debounce``: enter after N consecutive samples with v <= delta, leave
  after N consecutive samples with v > delta; a NaN (invalid) sample resets
  both counts.
- ``moving_average``: CONTACT iff the mean of the last N valid v <= delta
  (FREE until N have been seen); a NaN is skipped, not counted.

Minimum dwell: a wanted switch happens only when t - since >= min_dwell_s
(minus `DWELL_EPS`, the slack for tick times that are sums of periods); the
first switch is always allowed (since = -inf).  The rule's own memory
(counts, ring buffer) keeps running while a switch is held back.

Layer: numerics (numpy and errors.py only; no Drake).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from drake_handover.errors import fail

#: The modes (every module uses these names, never bare 0/1).
FREE = 0
CONTACT = 1
#: The rules `step` knows.
#: The registry of the switching rules (`rule.selector`; the scenario's
#: validation reads it).
KINDS = ("confidence", "threshold", "debounce", "moving_average")
#: Slack (s) when comparing the time since the last switch to the dwell.
DWELL_EPS = 1e-9


@dataclass(frozen=True)
class RuleParams:
    """One rule's parameters (see the module docstring)."""
    #: One of KINDS.
    kind: str
    #: delta_p of eq. (9), in (0, 1) (confidence only).
    entry_threshold: float = 0.99
    #: delta_p_exit, in [0, entry_threshold]; None means = entry_threshold.
    exit_threshold: float | None = None
    #: delta of eq. (2), metres, > 0 (the distance rules).
    delta: float = 0.02
    #: N of debounce / moving_average (>= 1).
    samples: int = 1
    #: Minimum time between switches, s (>= 0).
    min_dwell_s: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS:
            fail("selector", self.kind, ", ".join(repr(k) for k in KINDS))
        if self.exit_threshold is None:
            object.__setattr__(self, "exit_threshold", self.entry_threshold)
        if self.kind == "confidence":
            check_thresholds(self.entry_threshold, self.exit_threshold)
        if not (self.delta > 0 and math.isfinite(self.delta)):
            fail("delta", self.delta, "(0, inf)")
        if not (isinstance(self.samples, (int, np.integer))
                and self.samples >= 1):
            fail("samples", self.samples, "an integer >= 1")
        if not self.min_dwell_s >= 0:
            fail("min_dwell_s", self.min_dwell_s, ">= 0")

    @classmethod
    def from_rule(cls, rule, delta: float) -> "RuleParams":
        """From a `scenario.RuleConfig` and the contact distance delta
        (scenario.confidence.delta)."""
        samples = {"debounce": rule.debounce_samples,
                   "moving_average": rule.moving_average_samples}.get(
                       rule.selector, 1)
        return cls(kind=rule.selector, entry_threshold=rule.entry_threshold,
                   exit_threshold=rule.exit_threshold, delta=delta,
                   samples=int(samples), min_dwell_s=rule.min_dwell_s)

    @property
    def decision(self) -> str:
        """The decision value's name: probability or measured_distance."""
        return "probability" if self.kind == "confidence" else \
            "measured_distance"

    @property
    def ring_size(self) -> int:
        """Length of the moving-average ring (0 for the other rules)."""
        return self.samples if self.kind == "moving_average" else 0


def check_thresholds(entry: float, exit: float) -> None:
    """0 < delta_p < 1 and 0 <= delta_p_exit <= delta_p (eq. (9) with
    hysteresis); ScenarioError (a ValueError) otherwise."""
    if not 0.0 < entry < 1.0:
        fail("entry_threshold", entry, "(0, 1)")
    if not 0.0 <= exit <= entry:
        fail("exit_threshold", exit, f"[0, entry_threshold = {entry:g}]")


@dataclass(frozen=True)
class RuleState:
    """The state of n runs of one rule; every field has n rows."""
    #: FREE or CONTACT (int64).
    mode: np.ndarray
    #: Time of the last switch, s (-inf before the first).
    since: np.ndarray
    #: Switches so far (int64).
    count: np.ndarray
    #: debounce: consecutive samples with v <= delta (int64).
    inside: np.ndarray
    #: debounce: consecutive samples with v > delta (int64).
    outside: np.ndarray
    #: moving_average: (n, N) ring of the last valid distances.
    ring: np.ndarray
    #: moving_average: the ring slot written next (int64).
    slot: np.ndarray
    #: moving_average: valid samples in the ring, <= N (int64).
    filled: np.ndarray


def initial_state(params: RuleParams, n: int = 1) -> RuleState:
    """n runs in FREE, no switch yet, empty memory."""
    zeros = lambda: np.zeros(n, dtype=np.int64)  # noqa: E731
    return RuleState(mode=np.full(n, FREE, dtype=np.int64),
                     since=np.full(n, -math.inf), count=zeros(),
                     inside=zeros(), outside=zeros(),
                     ring=np.zeros((n, params.ring_size)), slot=zeros(),
                     filled=zeros())


# ---- what each rule wants -------------------------------------------------

def confidence_want(mode, probability, entry: float, exit: float):
    """Eq. (9) with hysteresis: from FREE, CONTACT iff P > entry; from
    CONTACT, FREE iff P <= exit (a NaN P keeps the mode)."""
    return np.where(mode == FREE, probability > entry,
                    ~(probability <= exit)).astype(np.int64)


def threshold_want(distance, delta: float):
    """Eq. (2): CONTACT iff the distance <= delta (NaN: FREE)."""
    return (distance <= delta).astype(np.int64)


def debounce_counts(inside, outside, distance, delta: float):
    """The consecutive counts after one sample: (inside, outside).  A NaN
    sample resets both."""
    valid = ~np.isnan(distance)
    within = distance <= delta
    return (np.where(within, inside + 1, 0),
            np.where(valid & ~within, outside + 1, 0))


def debounce_want(mode, inside, outside, samples: int):
    """Enter after `samples` in a row within delta, leave after `samples`
    in a row outside it."""
    return np.where(mode == FREE, inside >= samples,
                    ~(outside >= samples)).astype(np.int64)


def ring_push(ring, slot, filled, distance):
    """The ring after one sample: (ring, slot, filled); NaN is skipped."""
    size = ring.shape[1]
    rows = np.nonzero(~np.isnan(distance))[0]
    if not rows.size:
        return ring, slot, filled
    ring = ring.copy()
    ring[rows, slot[rows]] = distance[rows]
    slot = slot.copy()
    slot[rows] = (slot[rows] + 1) % size
    filled = filled.copy()
    filled[rows] = np.minimum(filled[rows] + 1, size)
    return ring, slot, filled


def moving_average_want(ring, filled, delta: float):
    """CONTACT iff the ring is full and its mean <= delta (summed afresh
    from the ring: no running sum to drift)."""
    size = ring.shape[1]
    mean = ring.sum(axis=1) / size
    return ((filled >= size) & (mean <= delta)).astype(np.int64)


def dwell_allows(since, t: float, min_dwell_s: float):
    """True where at least min_dwell_s (less DWELL_EPS) has passed."""
    return t - since >= min_dwell_s - DWELL_EPS


# ---- one tick ---------------------------------------------------------------

def step_confidence_scalar(mode: int, since: float, t: float, value: float,
                           entry: float, exit: float, min_dwell_s: float
                           ) -> int:
    """`step` of the ``confidence`` rule for one run, in plain Python
    floats (the Drake selector's per-tick path): the mode after the tick
    (a switch iff it differs from `mode`).  Same semantics, NaN included:
    a NaN P wants FREE from FREE and CONTACT from CONTACT."""
    if mode == FREE:
        want = CONTACT if value > entry else FREE
    else:
        want = FREE if value <= exit else CONTACT
    if want != mode and t - since >= min_dwell_s - DWELL_EPS:
        return want
    return mode


def step(params: RuleParams, state: RuleState, t: float, value
         ) -> tuple[RuleState, np.ndarray]:
    """One tick at time t with decision values `value` (n,): the new state
    and the (n,) bool mask of the runs that switched (their new mode is
    new_state.mode, the old one state.mode)."""
    value = np.asarray(value, dtype=float)
    kind, memory = params.kind, {}
    if kind == "confidence":
        want = confidence_want(state.mode, value, params.entry_threshold,
                               params.exit_threshold)
    elif kind == "threshold":
        want = threshold_want(value, params.delta)
    elif kind == "debounce":
        inside, outside = debounce_counts(state.inside, state.outside, value,
                                          params.delta)
        want = debounce_want(state.mode, inside, outside, params.samples)
        memory = dict(inside=inside, outside=outside)
    else:
        ring, slot, filled = ring_push(state.ring, state.slot, state.filled,
                                       value)
        want = moving_average_want(ring, filled, params.delta)
        memory = dict(ring=ring, slot=slot, filled=filled)
    switched = (want != state.mode) & dwell_allows(state.since, t,
                                                   params.min_dwell_s)
    if switched.any():
        memory.update(mode=np.where(switched, want, state.mode),
                      since=np.where(switched, t, state.since),
                      count=state.count + switched)
    return (replace(state, **memory) if memory else state), switched

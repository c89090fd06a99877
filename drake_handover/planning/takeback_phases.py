"""The take-back's phase logic, pure (numpy; no Drake).

Phases (`Phase`):
  WAIT     before t0 (switch_time_s): u2 holds the arms, the decision to
           the selector is 0;
  HOLD     from t0: the decision is 1 (u1 holds the box at the
           presentation pose).  The release rule is armed once the robots
           confidently carry the box themselves (P(share <= f) <= 1 -
           delta_p: the presenting person has let go); then each tick it
           looks at the evidence that the (taking) person carries it;
  RELEASE  the robots let go: the blend alpha of u1 into the opening law
           goes 0 -> 1 (min-jerk over squeeze_ramp_s: the internal force
           ramps down) while the pads open open_m along their normals
           (min-jerk over open_duration_s).  Once alpha = 1 the decision to
           the selector is max(P_left, P_right) of the per-pad contact
           criteria (eq. 8, d = 3), so the selector leaves contact only
           when BOTH pads are confidently off their grab points
           (P <= its exit threshold);
  RETREAT  after the selector's exit: u2 moves the pads a further
           retreat_m out along their normals and retreat_lift_m up, from
           their latched poses (never toward the box); the decision is 0.

Release rules (`release_rule`):
  confidence     eq. (9) with hysteresis (`rules.step`, kind
                 "confidence") on P(robots' share <= fraction) of
                 support.py eq. (2): release when it enters (P > delta_p);
  timer          a baseline: timer_s after the person takes hold;
  raw_threshold  a baseline: the first sample of the raw fused share
                 <= fraction.
The release is latched: once RELEASE, never back to HOLD.
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, replace
from enum import IntEnum

import numpy as np

from drake_handover.confidence import rules
from drake_handover.errors import fail
from drake_handover.planning.trajectories import min_jerk

RELEASE_RULES = ("confidence", "timer", "raw_threshold")


class Phase(IntEnum):
    WAIT = 0
    HOLD = 1
    RELEASE = 2
    RETREAT = 3


@dataclass(frozen=True)
class TakebackPhaseParams:
    """The numbers of the phase logic (scenario `takeback:`)."""
    switch_time_s: float = 0.3
    release_rule: str = "confidence"
    entry_threshold: float = 0.99
    release_exit_threshold: float = 0.5
    min_dwell_s: float = 0.0
    fraction: float = 0.3
    timer_s: float = 0.3
    squeeze_ramp_s: float = 0.15
    open_m: float = 0.04
    open_duration_s: float = 0.3
    retreat_m: float = 0.1
    retreat_lift_m: float = 0.05
    retreat_duration_s: float = 1.0

    def __post_init__(self):
        if self.release_rule not in RELEASE_RULES:
            fail("takeback.release_rule", self.release_rule,
                 ", ".join(RELEASE_RULES))
        rules.check_thresholds(self.entry_threshold,
                               self.release_exit_threshold)

    @classmethod
    def from_scenario(cls, scenario) -> "TakebackPhaseParams":
        """From a Scenario: every field named as one of
        `scenario.takeback`'s is that field; switch_time_s is hold's."""
        tb = scenario.takeback
        given = dict(switch_time_s=scenario.hold.switch_time_s)
        named = {f.name: getattr(tb, f.name) for f in dataclasses.fields(cls)
                 if f.name not in given and hasattr(tb, f.name)}
        return cls(**given, **named)

    @property
    def rule(self) -> rules.RuleParams:
        return rules.RuleParams("confidence",
                                entry_threshold=self.entry_threshold,
                                exit_threshold=self.release_exit_threshold,
                                min_dwell_s=self.min_dwell_s)


@dataclass(frozen=True)
class TakebackState:
    phase: Phase = Phase.WAIT
    t_release: float = math.nan
    t_exit: float = math.nan
    t_engaged: float = math.nan
    rule: rules.RuleState = None
    armed: bool = False


def initial_state(params: TakebackPhaseParams) -> TakebackState:
    return TakebackState(rule=rules.initial_state(params.rule, 1))


def wants_release(params: TakebackPhaseParams, state: TakebackState,
                  t: float, probability: float, share: float):
    """(release now?, the new rule state)."""
    kind = params.release_rule
    if kind == "confidence":
        rule, _ = rules.step(params.rule, state.rule, t, [probability])
        return bool(rule.mode[0] == rules.CONTACT), rule
    if kind == "timer":
        return (math.isfinite(state.t_engaged)
                and t >= state.t_engaged + params.timer_s - 1e-9), state.rule
    return bool(math.isfinite(share) and share <= params.fraction), \
        state.rule


def step(params: TakebackPhaseParams, state: TakebackState, t: float, *,
         probability: float, share: float, engaged: bool,
         mode: int) -> TakebackState:
    """One tick at time t: P of support.py eq. (2), the raw fused share,
    whether the person has taken hold (for the timer baseline), the
    selector's mode (FREE/CONTACT)."""
    if engaged and not math.isfinite(state.t_engaged):
        state = replace(state, t_engaged=t)
    if state.phase == Phase.WAIT:
        if t >= params.switch_time_s - 1e-9:
            state = replace(state, phase=Phase.HOLD)
        return state
    if state.phase == Phase.HOLD:
        if not state.armed:
            if probability <= 1.0 - params.entry_threshold:
                state = replace(state, armed=True)
            return state
        release, rule = wants_release(params, state, t, probability, share)
        state = replace(state, rule=rule)
        if release:
            state = replace(state, phase=Phase.RELEASE, t_release=t)
        return state
    if state.phase == Phase.RELEASE and mode == rules.FREE and \
            blend(params, state, t) >= 1.0:
        return replace(state, phase=Phase.RETREAT, t_exit=t)
    return state


def blend(params: TakebackPhaseParams, state: TakebackState,
          t: float) -> float:
    """alpha: 0 (u1) -> 1 (the opening law) over squeeze_ramp_s."""
    if state.phase < Phase.RELEASE:
        return 0.0
    if state.phase == Phase.RETREAT:
        return 1.0
    return min_jerk((t - state.t_release) / params.squeeze_ramp_s)[0]


def opening(params: TakebackPhaseParams, state: TakebackState,
            t: float) -> tuple[float, float]:
    """(distance out along each pad's normal, lift), m, from the poses
    latched at the release."""
    if state.phase < Phase.RELEASE:
        return 0.0, 0.0
    out = params.open_m * min_jerk(
        (t - state.t_release) / params.open_duration_s)[0]
    if state.phase < Phase.RETREAT:
        return out, 0.0
    s = min_jerk((t - state.t_exit) / params.retreat_duration_s)[0]
    return out + params.retreat_m * s, params.retreat_lift_m * s


def decision(params: TakebackPhaseParams, state: TakebackState, t: float,
             pad_probabilities) -> float:
    """The value the contact/free selector decides on (module doc)."""
    if state.phase == Phase.WAIT or state.phase == Phase.RETREAT:
        return 0.0
    if state.phase == Phase.HOLD or blend(params, state, t) < 1.0:
        return 1.0
    p = np.asarray(pad_probabilities, dtype=float)
    return float(np.max(np.where(np.isfinite(p), p, 1.0)))

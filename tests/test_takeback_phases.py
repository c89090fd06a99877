"""takeback_phases.py: the take-back's phase logic, without Drake."""

import math

import numpy.testing as npt
import pytest

from drake_handover.confidence import rules
from drake_handover.planning import takeback_phases as tp
from drake_handover.planning.takeback_phases import Phase


def _run(params, ticks, state=None):
    """ticks: (t, probability, share, engaged, mode) tuples."""
    state = tp.initial_state(params) if state is None else state
    for t, p, s, e, m in ticks:
        state = tp.step(params, state, t, probability=p, share=s, engaged=e,
                        mode=m)
    return state


def _held(params):
    """WAIT -> HOLD at t0, armed by a confident robots-carry P."""
    return _run(params, [(0.0, 0.0, 1.0, False, 0),
                         (0.3, 0.0, 1.0, False, 1),
                         (0.4, 0.001, 1.0, False, 1)])


def test_wait_then_hold_at_t0_and_no_release_before_armed():
    p = tp.TakebackPhaseParams(switch_time_s=0.3)
    s = _run(p, [(0.0, 1.0, 0.0, False, 0)])
    assert s.phase == Phase.WAIT
    assert tp.decision(p, s, 0.0, [1.0, 1.0]) == 0.0
    # At t0 the presenting person still carries it: P = 1 must not release.
    s = _run(p, [(0.3, 1.0, 0.0, False, 1), (0.31, 1.0, 0.0, False, 1)], s)
    assert s.phase == Phase.HOLD and not s.armed
    assert tp.decision(p, s, 0.31, [0.0, 0.0]) == 1.0
    s = _run(p, [(0.5, 0.001, 1.0, False, 1)], s)
    assert s.armed and s.phase == Phase.HOLD


def test_confidence_release_needs_p_above_delta_p():
    p = tp.TakebackPhaseParams()
    s = _run(p, [(1.0, 0.98, 0.5, True, 1), (1.001, 0.99, 0.4, True, 1)],
             _held(p))
    assert s.phase == Phase.HOLD       # P = delta_p is not > delta_p
    s = _run(p, [(1.002, 0.995, 0.2, True, 1)], s)
    assert s.phase == Phase.RELEASE and s.t_release == 1.002
    # Latched: evidence going away does not undo the release.
    s = _run(p, [(1.01, 0.0, 1.0, True, 1)], s)
    assert s.phase == Phase.RELEASE


def test_timer_baseline_counts_from_the_grip():
    p = tp.TakebackPhaseParams(release_rule="timer", timer_s=0.3)
    s = _run(p, [(1.0, 0.0, 1.0, True, 1), (1.29, 0.0, 1.0, True, 1)],
             _held(p))
    assert s.t_engaged == 1.0 and s.phase == Phase.HOLD
    s = _run(p, [(1.3, 0.0, 1.0, True, 1)], s)
    assert s.phase == Phase.RELEASE


def test_raw_threshold_baseline_uses_one_sample():
    p = tp.TakebackPhaseParams(release_rule="raw_threshold", fraction=0.3)
    s = _run(p, [(1.0, 0.0, 0.31, True, 1), (1.001, 0.0, math.nan, True, 1)],
             _held(p))
    assert s.phase == Phase.HOLD
    s = _run(p, [(1.002, 0.0, 0.3, True, 1)], s)
    assert s.phase == Phase.RELEASE


def test_blend_opening_and_exit_only_after_the_ramp_on_the_selectors_exit():
    p = tp.TakebackPhaseParams(squeeze_ramp_s=0.1, open_m=0.04,
                               open_duration_s=0.2, retreat_m=0.1,
                               retreat_lift_m=0.05, retreat_duration_s=1.0)
    s = _run(p, [(1.0, 1.0, 0.0, True, 1)], _held(p))
    assert s.phase == Phase.RELEASE
    assert tp.blend(p, s, 1.0) == 0.0
    npt.assert_allclose(tp.blend(p, s, 1.05), 0.5)
    assert tp.blend(p, s, 1.1) == 1.0
    assert tp.opening(p, s, 1.0) == (0.0, 0.0)
    npt.assert_allclose(tp.opening(p, s, 1.1), (0.02, 0.0))
    # While the squeeze ramps the selector is told "contact".
    assert tp.decision(p, s, 1.05, [0.0, 0.0]) == 1.0
    # Then the larger of the two pads' P: one pad still on -> contact.
    assert tp.decision(p, s, 1.2, [0.1, 0.97]) == 0.97
    assert tp.decision(p, s, 1.2, [0.1, math.nan]) == 1.0
    # A FREE mode during the ramp does not start the retreat.
    s = _run(p, [(1.05, 1.0, 0.0, True, 0)], s)
    assert s.phase == Phase.RELEASE
    s = _run(p, [(1.3, 1.0, 0.0, True, 0)], s)
    assert s.phase == Phase.RETREAT and s.t_exit == 1.3
    assert tp.decision(p, s, 1.4, [1.0, 1.0]) == 0.0   # never back to u1
    npt.assert_allclose(tp.opening(p, s, 2.3), (0.14, 0.05))
    npt.assert_allclose(tp.opening(p, s, 1.8), (0.04 + 0.05, 0.025))


def test_bad_parameters():
    with pytest.raises(ValueError, match="release_rule"):
        tp.TakebackPhaseParams(release_rule="never")
    with pytest.raises(ValueError):
        tp.TakebackPhaseParams(entry_threshold=0.5,
                               release_exit_threshold=0.7)
    assert tp.TakebackPhaseParams().rule.kind == "confidence"
    assert tp.initial_state(tp.TakebackPhaseParams()).rule.mode[0] == \
        rules.FREE

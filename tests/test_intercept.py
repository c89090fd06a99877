"""The intercept estimate (intercept.py): x_IC goes where the box stops,
the virtual object of eq. (14) meets it there, and an unreachable rest point
sends the arms to their safe point."""

import numpy as np
from numpy.testing import assert_allclose

from drake_handover.planning.intercept import (REACHABLE, UNCHECKED,
                                      InterceptEstimator, InterceptParams)
from drake_handover.planning.virtual_object_dynamics import (GammaFunction, VirtualObject,
                                           VirtualObjectParams)

PRIOR = np.array([0.6, 0.0, 0.7])
SAFE = np.array([0.3, 0.0, 0.6])
H = 0.0025


def run(estimator, path, T, reachable=True):
    """Step the estimator along path(t) -> (p, v), answering its reach
    checks with `reachable`; returns the final state and the x_IC log."""
    s = estimator.initial_state()
    log = []
    for k in range(int(round(T / H))):
        t = k * H
        p, v = path(t)
        if estimator.needs_check(s, t):
            s = estimator.record_check(s, p, reachable)
        s, _ = estimator.step(s, H, t, list(p), list(v))
        log.append(s[:3])
    return s, np.array(log)


def test_a_box_at_rest_away_from_the_prior_becomes_the_intercept():
    est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR)), SAFE)
    stop = PRIOR + [0.12, -0.08, 0.1]
    s, _ = run(est, lambda t: (stop, np.zeros(3)), 3.0)
    assert s[7] == REACHABLE
    assert_allclose(s[:3], stop, atol=1e-4)


def test_a_box_moving_in_puts_x_ic_on_its_line_of_travel():
    """While the box travels, x_IC goes to the point of its line of travel
    nearest the prior (eq. 2), and a pause out of reach shorter than
    out_of_reach_dwell_s leaves it there."""
    est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR)), SAFE)
    v = np.array([-0.3, 0.0, 0.0])
    start = PRIOR + [1.2, 0.1, 0.3]
    on_line = PRIOR + [0.0, 0.1, 0.3]      # nearest the prior

    def path(t):                           # a 0.6 s pause at t = 2.5 s
        if 2.5 <= t < 3.1:
            return start + v * 2.5, np.zeros(3)
        return start + v * (min(t, 2.5) + max(t - 3.1, 0.0)), v
    s, log = run(est, path, 3.3, reachable=False)
    assert_allclose(s[11:14], on_line, atol=1e-12)       # the target
    assert_allclose(log[int(2.5 / H)], on_line, atol=2e-3)
    assert np.max(np.linalg.norm(log[int(2.5 / H):] - on_line, axis=1)) \
        < 2e-3


def test_a_person_stopping_to_one_side_is_met_before_the_box_rests():
    """A box travelling in on a line 15 cm to the side of the prior: x_IC
    is on that line before the box stops; with travel_speed 0 (the box
    only at rest) it is still at the prior then."""
    stop = PRIOR + [0.0, 0.15, 0.0]
    start = stop + [1.0, 0.0, 0.3]

    def path(t):                           # min-jerk-like: 1 s in
        u = min(t / 1.0, 1.0)
        s = u * u * u * (10 - 15 * u + 6 * u * u)
        ds = 30 * u * u * (1 - u) ** 2 / 1.0
        return start + s * (stop - start), ds * (stop - start)
    for speed, near in ((0.15, True), (0.0, False)):
        est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR),
                                                 travel_speed=speed), SAFE)
        s, log = run(est, path, 1.0)
        lateral = log[-1][1]
        assert (abs(lateral - stop[1]) < 0.03) == near, (speed, lateral)


def test_an_unreachable_rest_point_sends_the_arms_to_the_safe_point():
    est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR)), SAFE)
    stop = PRIOR + [0.4, 0.0, 0.0]
    s, _ = run(est, lambda t: (stop, np.zeros(3)), 4.0, reachable=False)
    assert InterceptEstimator.out_of_reach(s)
    assert_allclose(s[:3], SAFE, atol=1e-4)
    # The box moves on (farther than recheck_distance): checked again.
    s2, _ = est.step(s, H, 4.0, list(stop + [0.0, 0.08, 0.0]), [0.0] * 3)
    assert s2[7] == UNCHECKED


def test_the_virtual_object_meets_a_box_that_stopped_off_the_prior():
    """gamma(x^e - x_IC) -> 1 and x^v -> x^e, where with x_IC fixed at
    the prior gamma stays below 1 and x^v short of the box."""
    stop = PRIOR + [0.12, 0.0, 0.0]
    params = VirtualObjectParams(gamma=GammaFunction("exp", gain=12.0))
    offsets = np.array([[0.0, 0.206, 0.0], [0.0, -0.206, 0.0]])

    def final(estimated):
        vo = VirtualObject(params, PRIOR)
        vo.reset(PRIOR)
        est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR)), SAFE)
        s = est.initial_state()
        for k in range(int(round(4.0 / H))):
            t = k * H
            if estimated:
                if est.needs_check(s, t):
                    s = est.record_check(s, stop, True)
                s, acc = est.step(s, H, t, list(stop), [0.0] * 3)
                vo.set_intercept(s[0:3], s[3:6], acc)
            pads = [vo.grab_point(o) for o in offsets]   # ideal arms
            vo.step(H, stop, np.zeros(3), np.zeros(3), offsets, pads,
                    np.tile(vo.v, (2, 1)))
        return vo
    fixed, moving = final(False), final(True)
    assert fixed.gamma < 0.9
    assert np.linalg.norm(fixed.position - stop) > 0.01
    assert moving.gamma > 1 - 1e-6
    assert np.linalg.norm(moving.position - stop) < 1e-4


def test_a_flicker_of_the_filter_is_not_travel():
    """A box at rest whose filtered velocity jumps for a few samples (the
    young filter's first, wrong sample) leaves x_IC at the prior; the
    same velocity held past travel_dwell_s moves it onto the line."""
    est = InterceptEstimator(InterceptParams(prior=tuple(PRIOR)), SAFE)
    start = PRIOR + [1.0, 0.0, 0.3]
    spike = np.array([-4.7, 1.8, 2.2])

    def flicker(t):
        return start, (spike if t < 0.05 else np.zeros(3))
    s, log = run(est, flicker, 0.5, reachable=False)
    assert np.max(np.linalg.norm(log - PRIOR, axis=1)) < 1e-12
    s, log = run(est, lambda t: (start, spike), 0.5, reachable=False)
    assert np.linalg.norm(s[11:14] - PRIOR) > 0.1

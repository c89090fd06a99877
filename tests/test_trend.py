"""The motion-compensated window (trend.py): exact on ramps, calibrated,
robust to gaps, and O(1) sums that equal a batch fit."""

import numpy as np
import pytest

from drake_handover.errors import ScenarioError
from drake_handover.confidence.trend import (TrendBank, TrendParams,
                                  endpoint_variance_factor, line_fit)


def test_noiseless_ramp_is_fitted_exactly_at_the_newest_sample():
    p = TrendParams(window=20, dim=3, delta=0.01, noise_std=0.0)
    bank = TrendBank(p, n=1)
    for k in range(100):
        t = 0.004 * k
        bank.update(t, [0.05 - 0.1 * t, 0.0, 0.002])
    t_last = 0.004 * 99
    np.testing.assert_allclose(bank.estimated_distance[0],
                               np.hypot(0.05 - 0.1 * t_last, 0.002), rtol=1e-9)
    # sigma~ = 0: P is the step at delta.
    assert bank.probability[0] == 0.0


def test_prediction_to_a_later_time_extrapolates_the_line():
    p = TrendParams(window=10, dim=1, delta=0.01, noise_std=0.0)
    bank = TrendBank(p, n=1)
    for k in range(10):
        bank.update(0.01 * k, [0.03 - 0.2 * 0.01 * k], t_eval=0.01 * k + 0.1)
    # At t = 0.19 the line is at 0.03 - 0.038 = -0.008, inside delta.
    np.testing.assert_allclose(bank.estimated_distance[0], 0.008, atol=1e-12)
    assert bank.probability[0] == 1.0


def test_variance_factor_of_equally_spaced_samples():
    for T in (3, 15, 30):
        p = TrendParams(window=T, dim=2, delta=0.01, noise_std=0.001)
        bank = TrendBank(p, n=1)
        for k in range(T):
            bank.update(0.001 * k, [0.0, 0.0])
        np.testing.assert_allclose(bank.variance_factor[0],
                                   endpoint_variance_factor(T), rtol=1e-9)


def test_probability_is_calibrated_on_moving_truths():
    rng = np.random.default_rng(0)
    n, T, d, sigma, delta = 20000, 30, 3, 0.002, 0.006
    bank = TrendBank(TrendParams(window=T, dim=d, delta=delta,
                                 noise_std=sigma), n=n)
    a = rng.uniform(-0.01, 0.01, (n, d))
    v = rng.uniform(-0.05, 0.05, (n, d))
    times = 0.004 * np.arange(T)
    for t in times:
        bank.update(t, a + v * (t - times[-1]) + rng.normal(0, sigma, (n, d)))
    inside = np.linalg.norm(a, axis=1) <= delta
    P = bank.probability
    for lo, hi in ((0.1, 0.5), (0.5, 0.9), (0.9, 1.01)):
        sel = (P >= lo) & (P < hi)
        assert sel.sum() > 300
        assert abs(inside[sel].mean() - P[sel].mean()) < 0.05
    confident = P > 0.99
    assert inside[confident].mean() >= 0.99


def test_invalid_samples_are_skipped_and_window_must_be_full():
    p = TrendParams(window=5, dim=1, delta=0.01, noise_std=0.001)
    bank = TrendBank(p, n=2)
    for k in range(5):
        bank.update(0.01 * k, [[0.0], [np.nan]])
    assert bank.probability[0] > 0.99
    assert bank.probability[1] == 0.0 and np.isnan(
        bank.estimated_distance[1])
    bank.update(0.05, [[0.0], [0.0]], valid=[False, True])
    assert bank.count.tolist() == [5, 1]


def test_running_sums_equal_a_batch_fit_after_many_updates():
    rng = np.random.default_rng(3)
    T, d = 7, 2
    bank = TrendBank(TrendParams(window=T, dim=d, delta=0.01, noise_std=None),
                     n=1)
    ts, xs = [], []
    t = 1e4
    for k in range(5000):
        t += rng.uniform(0.001, 0.01)
        x = rng.normal(0.0, 0.01, d) + 0.1
        if rng.random() < 0.1:
            bank.update(t, np.full(d, np.nan))
            continue
        bank.update(t, x)
        ts.append(t)
        xs.append(x)
    tt, xx = np.array(ts[-T:]), np.array(xs[-T:])
    A = np.column_stack([np.ones(T), tt - tt[-1]])
    coef, *_ = np.linalg.lstsq(A, xx, rcond=None)
    np.testing.assert_allclose(bank.estimated_distance[0],
                               np.linalg.norm(coef[0]), rtol=1e-7)


def test_flat_times_fall_back_to_the_mean():
    a, v, rss = line_fit(np.array([4.0]), np.zeros(1), np.zeros(1),
                         np.array([[0.4]]), np.zeros((1, 1)),
                         np.array([0.04 + 1e-6]), np.zeros(1))
    np.testing.assert_allclose(a, [[0.1]])
    np.testing.assert_allclose(v, [0.25])


@pytest.mark.parametrize("kwargs, field", [
    (dict(window=2, dim=1, delta=0.01), "window"),
    (dict(window=5, dim=0, delta=0.01), "dim"),
    (dict(window=5, dim=1, delta=float("inf")), "delta"),
    (dict(window=5, dim=1, delta=0.01, noise_std=-1.0), "noise_std"),
])
def test_bad_parameters_name_the_field(kwargs, field):
    with pytest.raises(ScenarioError, match=field):
        TrendParams(**kwargs)


def test_band_skip_equals_chndtr_everywhere():
    # P outside the proven band is exactly 0 or 1, and d = 1's two normal
    # CDFs equal ncx2 inside it (the fast path changes no number that
    # matters).
    from scipy import special
    from drake_handover.confidence.probability import _Z_ZERO, _one_radius
    from drake_handover.confidence.trend import trend_probability
    for d in (1, 3):
        p = TrendParams(window=10, dim=d, delta=0.02, noise_std=0.0099)
        est = np.linspace(0.0, 0.3, 6001)
        a_hat = np.zeros((est.size, d))
        a_hat[:, 0] = est
        v = np.full(est.size, endpoint_variance_factor(10))
        P, _ = trend_probability(p, np.full(est.size, 10), a_hat, v,
                                 np.zeros(est.size))
        s2 = 0.0099 ** 2 * v
        ref = np.clip(np.nan_to_num(special.chndtr(0.02 ** 2 / s2, d,
                                                   est ** 2 / s2)), 0, 1)
        np.testing.assert_allclose(P, ref, atol=1e-13)
        s = np.sqrt(s2)
        assert (P[est >= 0.02 + _Z_ZERO * s] == 0.0).all()
        assert (P[est <= 0.02 - _one_radius(d) * s] == 1.0).all()


def test_prediction_gate_rejects_wrong_samples_on_a_moving_truth():
    # A ramp at 0.12 m/s with 20 % wrong samples of +-50 mm: the gate
    # (k = 3) measures residuals from the window's line, so inliers pass
    # while moving and the fit equals the fit of the inliers alone.
    rng = np.random.default_rng(1)
    T, sigma, n_s = 100, 0.0099, 600
    gated = TrendBank(TrendParams(window=T, dim=1, delta=0.02,
                                  noise_std=sigma, outlier_gate=3.0), n=1)
    clean = TrendBank(TrendParams(window=T, dim=1, delta=0.02,
                                  noise_std=sigma), n=1)
    rejected = wrong_passed = 0
    for k in range(n_s):
        t = 0.001 * k
        truth = 0.1 - 0.12 * t
        noise = rng.normal(0, sigma)
        wrong = k >= T and rng.random() < 0.2
        x = truth + noise + (0.05 * rng.choice([-1, 1]) if wrong else 0.0)
        before = gated.count[0], gated.head[0]
        gated.update(t, [[x]])
        took = (gated.count[0], gated.head[0]) != before
        rejected += not took
        wrong_passed += wrong and took
        if not wrong:
            clean.update(t, [[x]])
    wrong_total = 0.2 * (n_s - T)
    assert wrong_passed < 0.1 * wrong_total
    assert rejected < 1.1 * wrong_total
    # Its estimate of the distance now is that of a clean fit (within its
    # own std sigma sqrt(4 / T) = 2 mm).
    assert abs(gated.estimated_distance[0] - (0.1 - 0.12 * 0.599)) < 0.006


def test_prediction_gate_restarts_after_half_a_window_of_rejections():
    T = 10
    bank = TrendBank(TrendParams(window=T, dim=1, delta=0.02, noise_std=0.001,
                                 outlier_gate=4.0), n=1)
    for k in range(T):
        bank.update(0.001 * k, [[0.0]])
    assert bank.probability[0] == 1.0
    # The world jumps 0.5 m: rejected 4 times, then the window restarts
    # (P held meanwhile) and refills from the new samples.
    for k in range(T, T + 4):
        bank.update(0.001 * k, [[0.5]])
        assert bank.rejected[0] == k - T + 1 and bank.count[0] == T
    bank.update(0.001 * (T + 4), [[0.5]])
    assert bank.count[0] == 1 and bank.probability[0] == 1.0
    for k in range(T + 5, 2 * T + 4):
        bank.update(0.001 * k, [[0.5]])
    assert bank.count[0] == T and bank.probability[0] == 0.0

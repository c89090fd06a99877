"""The motion-compensated window (trend.py): exact on ramps, calibrated,
robust to gaps, and O(1) sums that equal a batch fit."""

import numpy as np
import pytest

from drake_handover.errors import ScenarioError
from drake_handover.trend import (TrendBank, TrendParams,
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

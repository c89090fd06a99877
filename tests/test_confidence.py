"""The confidence core (eqs. 5-8, docs/paper_reading.md): window, models, validation."""

import math

import numpy as np
import numpy.testing as npt
import pytest
from scipy import stats

from drake_handover.confidence import probability as cf
from drake_handover.confidence.probability import ConfidenceParams, window_probability
from drake_handover.confidence.windows import ScalarWindow, WindowBank


def _stream(rng, n, d, mean=0.004, std=0.002, outliers=0.05, drops=0.05):
    x = rng.normal(mean, std, (n, d))
    x[rng.random(n) < outliers] += 0.05
    x[rng.random(n) < drops] = np.nan
    valid = rng.random(n) > drops
    return x, valid


def test_chi_mean_matches_scipy():
    for d in (1, 2, 3, 6, 20):
        assert cf.chi_mean(d) == pytest.approx(stats.chi(d).mean(), rel=1e-12)


@pytest.mark.parametrize("model", cf.PROBABILITY_MODELS)
@pytest.mark.parametrize("noise_std", [0.002, None])
def test_running_window_equals_batch_recomputation(model, noise_std):
    """After every update the O(1) window equals a batch recomputation on the
    last T_k valid samples, for all three models."""
    rng = np.random.default_rng(7)
    T, d = 15, 6
    p = ConfidenceParams(window=T, dim=d, delta=0.02, model=model,
                         noise_std=noise_std)
    w = ScalarWindow(p)
    x, valid = _stream(rng, 400, d)
    kept = []
    for k in range(len(x)):
        w.update(x[k], valid[k])
        if valid[k] and np.all(np.isfinite(x[k])):
            kept.append(x[k])
        if len(kept) >= T:
            batch = window_probability(np.array(kept[-T:]), p)
            assert w.probability == pytest.approx(float(batch), abs=1e-12)
            npt.assert_allclose(w.mean_vector, np.mean(kept[-T:], axis=0),
                                atol=1e-15)
        else:
            assert w.probability == 0.0   # never claim contact without data


def test_no_drift_after_a_million_updates():
    """Running sums are re-summed from the ring buffer, so after 10^6
    updates on large-offset data they still equal a batch recomputation."""
    rng = np.random.default_rng(3)
    T = 30
    p = ConfidenceParams(window=T, dim=1, delta=0.02, noise_std=0.01)
    w = ScalarWindow(p)
    x = 1e6 + rng.normal(0.0, 0.01, 1_000_000)
    for v in x.tolist():
        w.update((v,))
    tail = x[-T:]
    assert w.sum_x[0] == pytest.approx(tail.sum(), rel=1e-15, abs=1e-8)
    assert w.sum_x2 == pytest.approx((tail ** 2).sum(), rel=1e-14)
    assert w.mean_vector[0] == pytest.approx(tail.mean(), rel=1e-15)


def test_scalar_and_vectorised_paths_agree():
    rng = np.random.default_rng(11)
    for model in cf.PROBABILITY_MODELS:
        for gate in (0.0, 4.0):
            p = ConfidenceParams(window=10, dim=3, delta=0.02, model=model,
                                 noise_std=0.002, outlier_gate=gate)
            s, b = ScalarWindow(p), WindowBank(p, n=1)
            x, valid = _stream(rng, 300, 3)
            for k in range(len(x)):
                s.update(x[k], valid[k])
                b.update(x[k:k + 1], valid[k:k + 1])
                assert s.probability == pytest.approx(b.probability[0],
                                                      abs=1e-12)
            npt.assert_allclose(s.get_state(), b.get_state(), atol=1e-15)


def test_bank_windows_are_independent():
    rng = np.random.default_rng(5)
    p = ConfidenceParams(window=8, dim=2, delta=0.02, noise_std=0.003)
    n = 5
    bank = WindowBank(p, n=n)
    singles = [ScalarWindow(p) for _ in range(n)]
    for _ in range(50):
        x = rng.normal(0.01, 0.003, (n, 2))
        valid = rng.random(n) > 0.2
        bank.update(x, valid)
        for i, s in enumerate(singles):
            s.update(x[i], valid[i])
    npt.assert_allclose(bank.probability, [s.probability for s in singles],
                        atol=1e-12)


def test_posterior_is_the_noncentral_chi2_of_the_mean():
    T, d, sigma, delta = 15, 6, 0.003, 0.01
    rng = np.random.default_rng(0)
    win = rng.normal(0.002, sigma, (T, d))
    p = ConfidenceParams(window=T, dim=d, delta=delta, noise_std=sigma)
    m = win.mean(axis=0)
    expected = stats.ncx2.cdf(T * delta ** 2 / sigma ** 2, d,
                              T * m @ m / sigma ** 2)
    assert float(window_probability(win, p)) == pytest.approx(expected,
                                                              rel=1e-10)


def test_paper_models_use_the_norms_moments():
    rng = np.random.default_rng(1)
    T, d, delta = 30, 1, 0.02
    win = rng.normal(0.01, 0.007, (T, d))
    r = np.linalg.norm(win, axis=1)
    mu, var = r.mean(), r.var(ddof=1)
    pn = ConfidenceParams(window=T, dim=d, delta=delta, model="paper_normal")
    assert float(window_probability(win, pn)) == pytest.approx(
        stats.norm.cdf(delta, mu, math.sqrt(var)), rel=1e-10)
    pc = ConfidenceParams(window=T, dim=d, delta=delta, model="paper_chi")
    md = cf.chi_mean(d)
    scale = math.sqrt(var / (d - md ** 2))
    assert float(window_probability(win, pc)) == pytest.approx(
        stats.chi(d, loc=mu - scale * md, scale=scale).cdf(delta), rel=1e-10)


def test_posterior_is_calibrated():
    """On 2x10^4 windows whose constant true Delta is spread uniformly over a
    ball around delta (the flat prior), P is calibrated: in every P bin the
    fraction truly within delta matches the mean P, and among P >= 0.9 at
    least 90% are truly within delta."""
    rng = np.random.default_rng(2024)
    n, T, d, sigma, delta = 20000, 15, 6, 0.004, 0.02
    u = rng.normal(size=(n, d))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    radius = 1.3 * delta * rng.random(n) ** (1.0 / d)  # uniform in the ball
    true = u * radius[:, None]
    win = true[:, None, :] + rng.normal(0, sigma, (n, T, d))
    p = window_probability(win, ConfidenceParams(window=T, dim=d, delta=delta,
                                                 noise_std=sigma))
    inside = radius <= delta
    sure = p >= 0.9
    assert sure.sum() > 500
    assert inside[sure].mean() >= 0.9
    edges = np.linspace(0.0, 1.0, 11)
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (p >= lo) & (p < hi if hi < 1 else p <= hi)
        if sel.sum() >= 200:
            assert abs(inside[sel].mean() - p[sel].mean()) < 0.06, (lo, hi)


def test_nan_and_invalid_samples_are_skipped_not_zero_filled():
    p = ConfidenceParams(window=3, dim=1, delta=0.02, noise_std=0.001)
    w = ScalarWindow(p)
    for v, ok in [(0.1, True), (np.nan, True), (0.0, False), (0.1, True)]:
        w.update([v], ok)
    assert w.count == 2 and w.probability == 0.0
    w.update([0.1])
    assert w.full and w.mean_vector[0] == pytest.approx(0.1)
    assert w.probability < 1e-12


def test_outlier_gate_rejects_wrong_samples_but_follows_a_real_move():
    p = ConfidenceParams(window=10, dim=3, delta=0.02, noise_std=0.001,
                         outlier_gate=5.0)
    w = ScalarWindow(p)
    rng = np.random.default_rng(0)
    for _ in range(10):
        w.update(rng.normal(0, 0.001, 3))
    w.update([0.3, 0.0, 0.0])            # one wrong sample: rejected
    assert w.measured_distance < 0.01
    assert w.probability > 0.99
    for _ in range(5):                    # the world really moved: follow it
        w.update(np.array([0.3, 0.0, 0.0]) + rng.normal(0, 0.001, 3))
    assert w.measured_distance > 0.29
    for _ in range(10):
        w.update(np.array([0.3, 0.0, 0.0]) + rng.normal(0, 0.001, 3))
    assert w.full and w.probability < 1e-6


def test_zero_noise_is_a_step_not_a_division_by_zero():
    for model in cf.PROBABILITY_MODELS:
        p = ConfidenceParams(window=4, dim=2, delta=0.02, model=model,
                             noise_std=0.0)
        inside = np.full((4, 2), 0.01)     # norm 0.0141 <= delta
        outside = np.full((4, 2), 0.015)   # norm 0.0212 > delta
        with np.errstate(all="raise"):
            assert float(window_probability(inside, p)) == 1.0
            assert float(window_probability(outside, p)) == 0.0


def test_estimated_noise_recovers_sigma():
    rng = np.random.default_rng(9)
    T, d, sigma = 200, 3, 0.004
    win = rng.normal(0.0, sigma, (T, d))
    known = ConfidenceParams(window=T, dim=d, delta=0.002, noise_std=sigma)
    est = ConfidenceParams(window=T, dim=d, delta=0.002, noise_std=None)
    assert float(window_probability(win, est)) == pytest.approx(
        float(window_probability(win, known)), abs=0.05)


@pytest.mark.parametrize("kwargs, name", [
    (dict(window=1, dim=1, delta=0.02), "window"),
    (dict(window=5, dim=0, delta=0.02), "dim"),
    (dict(window=5, dim=1, delta=0.0), "delta"),
    (dict(window=5, dim=1, delta=0.02, noise_std=-0.1), "noise_std"),
    (dict(window=3, dim=3, delta=0.02, noise_std=None), "window"),
    (dict(window=5, dim=1, delta=0.02, model="gauss"), "model"),
    (dict(window=5, dim=1, delta=0.02, outlier_gate=-1.0), "outlier_gate"),
])
def test_bad_parameters_name_the_parameter_and_range(kwargs, name):
    kwargs.setdefault("noise_std", 0.01)
    with pytest.raises(ValueError, match=name) as info:
        ConfidenceParams(**kwargs)
    assert "allowed" in str(info.value)


@pytest.mark.parametrize("entry, exit, name", [
    (1.5, 0.5, "entry_threshold"), (0.0, 0.0, "entry_threshold"),
    (0.9, 0.95, "exit_threshold"), (0.9, -0.1, "exit_threshold")])
def test_bad_thresholds(entry, exit, name):
    with pytest.raises(ValueError, match=name):
        cf.check_thresholds(entry, exit)
    cf.check_thresholds(0.99, 0.99)   # the paper's rule exactly is allowed


@pytest.mark.parametrize("d", [1, 2, 3, 6])
def test_outside_the_band_chndtr_is_exactly_zero_or_one(d):
    # The posterior skips ncx2 where the bounds prove P is 0 or 1 in double
    # precision; scipy's chndtr must agree there, bit for bit.
    from scipy import special
    for a in (3.0, 11.07, 14.0, 40.0):          # delta / s
        r1 = cf._one_radius(d)
        if a > r1:
            m = np.linspace(0.0, a - r1, 4001)
            npt.assert_array_equal(special.chndtr(a * a, d, m * m), 1.0)
        m = np.linspace(a + cf._Z_ZERO, a + cf._Z_ZERO + 60.0, 4001)
        npt.assert_array_equal(special.chndtr(a * a, d, m * m), 0.0)


@pytest.mark.parametrize("noise_std", [0.004, None])
def test_banded_posterior_equals_chndtr_everywhere(noise_std):
    from scipy import special
    rng = np.random.default_rng(8)
    T, d, delta = 20, 2, 0.02
    p = ConfidenceParams(window=T, dim=d, delta=delta, noise_std=noise_std)
    centres = rng.uniform(0.0, 0.1, (4000, 1)) * np.array([[0.6, 0.8]])
    win = centres[:, None, :] + 0.004 * rng.standard_normal((4000, T, d))
    got = window_probability(win, p)
    m = win.mean(axis=1)
    if noise_std is None:
        resid = win - m[:, None, :]
        sigma2 = np.einsum("ktd,ktd->k", resid, resid) / ((T - 1) * d)
    else:
        sigma2 = noise_std ** 2
    s2 = sigma2 / T
    want = special.chndtr(delta ** 2 / s2, d, np.sum(m * m, axis=1) / s2)
    if noise_std is None:
        # The reference sigma~ is summed differently: tails agree to 1e-6.
        npt.assert_allclose(got, want, rtol=1e-6, atol=0)
    else:
        npt.assert_allclose(got, want, rtol=1e-12, atol=0)
    # Skipping ncx2 never turns a 0 or a 1 into anything else.
    npt.assert_array_equal(got[want == 0.0], 0.0)
    npt.assert_array_equal(got[want == 1.0], 1.0)
    assert 0 < np.mean((got > 0) & (got < 1)) < 1
    assert np.any(got == 0.0) and np.any(got == 1.0)


def test_evidence_window_sizes_t_k_by_the_noise():
    # T_k = max(window, ceil((r sigma / delta)^2)): the window mean's std is
    # at most delta / r, so a window at distance 0 reaches
    # P = 2 Phi(r) - 1 whatever sigma (d = 1), and a window one sample
    # shorter could not.
    from drake_handover.confidence.probability import evidence_window
    from drake_handover.confidence.windows import ScalarWindow
    delta, r = 0.0014, 5.4
    assert evidence_window(15, 0.0, 0.003, delta) == 15
    assert evidence_window(15, r, None, delta) == 15
    assert evidence_window(15, r, 0.001, delta) == 15
    for sigma, T in ((0.002, 60), (0.003, 134)):
        assert evidence_window(15, r, sigma, delta) == T
        for n, ok in ((T, True), (T - 1, False)):
            w = ScalarWindow(ConfidenceParams(window=n, dim=1, delta=delta,
                                              noise_std=sigma))
            for _ in range(n):
                w.update([0.0])
            target = 2 * stats.norm.cdf(r) - 1
            assert (w.probability >= target - 1e-12) == ok


def test_the_switching_sizes_the_window_and_caps_it():
    from drake_handover.chains.switching import confidence_params
    from drake_handover.scenario import ScenarioError, load_scenario
    sc = load_scenario("scenarios/handover.yaml")
    sc.mocap.noise_std = 0.003
    p = confidence_params(sc, sc.rule, 1, 0.003, 1 / 240)
    assert p.window == 134
    assert p.drift_var == pytest.approx(sc.confidence.drift_std ** 2 / 240)
    sc.confidence.evidence_ratio = 400.0
    with pytest.raises(ScenarioError, match="evidence_ratio"):
        confidence_params(sc, sc.rule, 1, 0.003, 1 / 240)


@pytest.mark.parametrize("model", cf.PROBABILITY_MODELS)
@pytest.mark.parametrize("d", [1, 3, 6])
@pytest.mark.parametrize("noise_std", [0.004, None])
@pytest.mark.parametrize("drift_var", [0.0, 1e-6])
def test_one_formula_equals_the_vectorised_oracle(model, d, noise_std,
                                                  drift_var):
    """`probability_from_sums` (the package's one formula, one window in
    floats) against the vectorised oracle (tests/probability_oracle.py)
    within 1e-12, on windows across the band where P is neither 0 nor 1,
    partial and empty windows, and stale ones."""
    from probability_oracle import probability_from_sums_vectorised
    T, delta = 12, 0.01
    rng = np.random.default_rng(d * 100 + (noise_std is None))
    cases = [dict()]
    if model == "posterior" and d == 1:
        cases.append(dict(delta_in=0.004))
    for extra in cases:
        p = ConfidenceParams(window=T, dim=d, delta=delta, model=model,
                             noise_std=noise_std, drift_var=drift_var,
                             **extra)
        n = 400
        count = rng.integers(0, T + 1, n)
        count[:300] = T
        x = rng.normal(0, 0.004, (n, T, d)) + rng.uniform(
            -0.03, 0.03, (n, 1, d)) / np.sqrt(d)
        x *= (np.arange(T)[None, :, None] < count[:, None, None])
        r2 = np.einsum("ntd,ntd->nt", x, x)
        sum_x, sum_x2, sum_r = x.sum(1), r2.sum(1), np.sqrt(r2).sum(1)
        gap = rng.integers(0, 30, n)
        want_p, want_e = probability_from_sums_vectorised(
            p, count, sum_x, sum_x2, sum_r, sum_x2, gap)
        for i in range(n):
            got_p, got_e = cf.probability_from_sums(
                p, int(count[i]), sum_x[i].tolist(), float(sum_x2[i]),
                float(sum_r[i]), int(gap[i]))
            assert abs(got_p - want_p[i]) <= 1e-12, (i, got_p, want_p[i])
            if math.isnan(want_e[i]):
                assert math.isnan(got_e)
            else:
                assert got_e == pytest.approx(want_e[i], rel=1e-12, abs=0)
        assert 0.0 < want_p.mean() < 1.0      # both sides of the band

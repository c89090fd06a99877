"""support.py: the momentum observer, the pad wrenches, the fusion and the
one-sided probability of eq. (2), on analytic examples (no Drake)."""

import math

import numpy as np
import numpy.testing as npt

from drake_handover.control import support


def _planar_2link(q, v):
    """M(q) and C(q, v) v of a planar two-link arm (unit masses and
    lengths, centres at mid-link, I = 1/12)."""
    I, lc = 1.0 / 12.0, 0.5
    a = 2 * I + lc ** 2 + (1.0 + lc ** 2)
    b, d = lc, I + lc ** 2
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    M = np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])
    Cv = np.array([-b * s2 * (2 * v[0] * v[1] + v[1] ** 2),
                   b * s2 * v[0] ** 2])
    Mdot = np.array([[-2 * b * s2 * v[1], -b * s2 * v[1]],
                     [-b * s2 * v[1], 0.0]])
    return M, Cv, Mdot


def test_coriolis_transpose_term_matches_mdot_minus_c():
    q, v = np.array([0.3, 0.9]), np.array([0.7, -1.3])
    M, Cv, Mdot = _planar_2link(q, v)
    eps = 1e-7
    M_ahead, _, _ = _planar_2link(q + eps * v, v)
    got = support.coriolis_transpose_term(M, M_ahead, eps, v, Cv)
    npt.assert_allclose(got, Mdot @ v - Cv, atol=1e-5)
    # The property the observer relies on: M_dot = C + C^T, so
    # C^T v + C v = M_dot v.
    npt.assert_allclose(got + Cv, Mdot @ v, atol=1e-5)


def test_observer_converges_to_the_external_force_at_its_bandwidth():
    """A 1-D mass (M = 2) pushed by a constant external force: the residual
    is a first-order low-pass of it with time constant 1/K."""
    m, h, K, f_ext, tau = 2.0, 1e-4, 50.0, 3.0, 1.0
    v, r, integral = 0.0, np.zeros(1), np.zeros(1)
    p0 = np.array([m * v])
    zeros = np.zeros(1)
    t = 0.0
    for _ in range(int(round(0.02 / h))):       # one time constant
        v += h * (tau + f_ext) / m
        t += h
        r, integral = support.observer_step(
            r, integral, np.array([m * v]), p0, np.array([tau]), zeros,
            zeros, zeros, K, h)
    npt.assert_allclose(r[0], f_ext * (1 - math.exp(-K * t)), rtol=0.01)
    for _ in range(int(round(0.2 / h))):
        v += h * (tau + f_ext) / m
        r, integral = support.observer_step(
            r, integral, np.array([m * v]), p0, np.array([tau]), zeros,
            zeros, zeros, K, h)
    npt.assert_allclose(r[0], f_ext, rtol=1e-3)


def test_pad_wrenches_invert_the_external_torque():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(12, 14))
    F = rng.normal(size=12)
    r = -J.T @ F
    npt.assert_allclose(support.pad_wrenches(J, r, ridge=0.0), F, atol=1e-9)
    assert math.isclose(support.pad_support(J, r), F[5] + F[11],
                        abs_tol=1e-6)


def test_mocap_share_and_reference():
    assert support.mocap_share(0.70, 0.70, 1500.0, 15.0) == 1.0
    npt.assert_allclose(support.mocap_share(0.71, 0.70, 1500.0, 15.0), 0.0,
                        atol=1e-12)
    z, n = 0.0, 0
    for zm in (0.70, 0.72):
        z, n = support.update_reference(z, n, zm, s_obs=1.0)
    assert (n, round(z, 9)) == (2, 0.71)
    # Frozen while the observer says the robots do not carry it all, and on
    # a missing sample.
    assert support.update_reference(z, n, 0.9, s_obs=0.5) == (z, n)
    assert support.update_reference(z, n, math.nan, s_obs=1.0) == (z, n)
    # At most max_count samples: a running mean that can still move.
    z, n = support.update_reference(0.0, 5, 1.0, 1.0, max_count=5)
    assert (n, z) == (5, 0.2)


def test_fusion_is_the_inverse_variance_mean():
    assert support.fuse_shares(1.0, 0.1, 0.0, 0.1) == 0.5
    npt.assert_allclose(support.fuse_shares(1.0, 0.1, 0.0, 0.2), 0.8)
    assert support.fuse_shares(0.7, 0.1, math.nan, 0.1) == 0.7
    assert support.fuse_shares(0.7, 0.1, 0.0, math.inf) == 0.7
    npt.assert_allclose(support.fused_sigma(0.1, 0.1), 0.1 / math.sqrt(2))


def test_share_probability_is_monotone_zero_until_full_and_calibrated():
    means = np.linspace(-0.5, 1.5, 41)
    p = support.share_probability(means, True, 0.3, 0.05)
    assert np.all(np.diff(p) <= 0)
    npt.assert_allclose(support.share_probability(0.3, True, 0.3, 0.05), 0.5)
    assert support.share_probability(0.0, False, 0.3, 0.05) == 0.0
    assert support.share_probability(math.nan, True, 0.3, 0.05) == 0.0
    npt.assert_array_equal(support.share_probability([0.2, 0.4], True, 0.3,
                                                     0.0), [1.0, 0.0])
    # Calibration: true shares s ~ U(0, 0.6), window means s + N(0, sw^2);
    # binned P matches the frequency of s <= f.
    rng = np.random.default_rng(0)
    s = rng.uniform(0.0, 0.6, 200_000)
    sw = 0.04
    m = s + rng.normal(0.0, sw, s.size)
    # Under the flat prior the posterior is exact for s uniform over a
    # range much wider than sw: compare in the middle.
    p = support.share_probability(m, True, 0.3, sw)
    for lo in (0.1, 0.3, 0.5, 0.7, 0.9):
        b = (p >= lo - 0.05) & (p < lo + 0.05)
        npt.assert_allclose(np.mean(s[b] <= 0.3), np.mean(p[b]), atol=0.02)


def test_window_mean_sigma():
    rng = np.random.default_rng(3)
    e = rng.normal(0.0, 0.1, 100_000)
    npt.assert_allclose(support.window_mean_sigma(e, 25), 0.1 / 5, rtol=0.05)
    assert math.isnan(support.window_mean_sigma(e[:3], 25))
    # A bias stays in (RMS, not std): the calibration covers it.
    npt.assert_allclose(support.window_mean_sigma(np.full(50, 0.2), 10), 0.2)

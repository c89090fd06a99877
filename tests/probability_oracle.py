"""The probability of eq. (8) vectorised over n windows: the test oracle of
the package's one formula, `drake_handover.confidence.probability.
probability_from_sums` (one window, plain floats).  test_confidence.py
checks they agree within 1e-12 on every model and case.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from drake_handover.confidence.probability import (
    _STEP_RATIO, _Z_ZERO, ConfidenceParams, _one_radius, chi_mean,
    inflated_variance)


def probability_from_sums_vectorised(params: ConfidenceParams, count, sum_x, sum_x2,
                          sum_r, sum_r2, gap=None
                          ) -> tuple[np.ndarray, np.ndarray]:
    """P of eq. (8) and the distance estimate, from a window's sums.

    count (n,), sum_x (n, d) = sum of relative vectors, sum_x2 (n,) = sum of
    ||x||^2, sum_r (n,) = sum of ||x||, sum_r2 (n,) = sum of ||x||^2 (same as
    sum_x2; kept apart for clarity of the two families).  Returns
    (probability (n,), estimated_distance (n,)); P = 0 where count < T_k.
    gap (n,): updates since each window's newest valid sample; with
    params.drift_var > 0 the estimate's variance is inflated by the
    staleness law (`inflated_variance`).
    """
    T, d, delta = params.window, params.dim, params.delta
    count = np.asarray(count, dtype=float)
    full = count >= T
    n_safe = np.maximum(count, 1.0)
    mean = sum_x / n_safe[:, None]
    mean_sq = np.einsum("ij,ij->i", mean, mean)
    extra = (None if gap is None or params.drift_var <= 0
             or not np.any(gap) else
             inflated_variance(0.0, np.asarray(gap, float), params.drift_var))
    if params.model == "posterior":
        p, estimate = _posterior(params, full, mean_sq, n_safe, sum_x2,
                                 extra, mean[:, 0])
        return p, np.where(count > 0, estimate, np.nan)
    mu = sum_r / n_safe
    var = np.maximum(sum_r2 - n_safe * mu * mu, 0.0) / np.maximum(
        n_safe - 1.0, 1.0)
    if extra is not None:
        var = var + extra
    std = np.sqrt(var)
    estimate = mu
    step = std <= _STEP_RATIO * delta
    std_safe = np.where(step, 1.0, std)
    if params.model == "paper_normal":
        p = special.ndtr((delta - mu) / std_safe)
    else:  # paper_chi: r = loc + scale * chi_d, moment-matched.
        md = chi_mean(d)
        scale = std_safe / math.sqrt(max(d - md * md, 1e-300))
        loc = mu - scale * md
        z = np.maximum((delta - loc) / scale, 0.0)
        p = special.gammainc(d / 2.0, 0.5 * z * z)
    p = np.where(step, (mu <= delta).astype(float), p)
    p = np.where(full, np.clip(np.nan_to_num(p, nan=0.0), 0.0, 1.0), 0.0)
    estimate = np.where(count > 0, estimate, np.nan)
    return p, estimate


def _interval(params: ConfidenceParams, full, mean_sq, n_safe, sum_x2,
              extra, signed):
    """P(-delta <= Delta <= delta_in) = Phi((delta_in - m) / s)
    - Phi((-delta - m) / s), Delta | data ~ N(m, s^2) with s^2 =
    sigma~^2 / T_k (+ the staleness law's `extra`), d = 1."""
    T, delta, delta_in = params.window, params.delta, params.delta_in
    if params.noise_std is not None:
        s2 = float(params.noise_std) ** 2 / T
    else:
        resid = np.maximum(sum_x2 - n_safe * mean_sq, 0.0)
        s2 = resid / np.maximum(n_safe - 1.0, 1.0) / T
    if extra is not None:
        s2 = s2 + extra
    s = np.sqrt(s2)
    step = s <= _STEP_RATIO * delta
    s_safe = np.where(step, 1.0, s)
    p = (special.ndtr((delta_in - signed) / s_safe)
         - special.ndtr((-delta - signed) / s_safe))
    p = np.where(step, ((signed >= -delta) & (signed <= delta_in)).astype(
        float), p)
    return np.where(full, np.clip(np.nan_to_num(p, nan=0.0), 0.0, 1.0), 0.0)


def _posterior(params: ConfidenceParams, full, mean_sq, n_safe, sum_x2,
               extra=None, signed=None):
    """The posterior model's (P, ||m||); ncx2 only inside the band of ||m||
    where P is neither 0 nor 1 (bounds above `_one_radius`); `extra` (n,)
    the staleness law's added variance (None: none)."""
    T, d, delta = params.window, params.dim, params.delta
    estimate = np.sqrt(mean_sq)
    if params.delta_in > 0:
        return _interval(params, full, mean_sq, n_safe, sum_x2, extra,
                         signed), estimate
    if params.noise_std is not None and extra is None:
        # One sigma~ for every window: scalar arithmetic, same values.
        sigma = float(params.noise_std)
        if sigma <= _STEP_RATIO * delta:
            return (full & (estimate <= delta)).astype(float), estimate
        s2 = sigma * sigma / T
        step = np.False_
    elif params.noise_std is not None:
        sigma = float(params.noise_std)
        s2 = inflated_variance(sigma * sigma / T, extra, 1.0)
        step = s2 <= (_STEP_RATIO * delta) ** 2
        s2 = np.where(step, 1.0, s2)
    else:
        resid = np.maximum(sum_x2 - n_safe * mean_sq, 0.0)
        sigma = np.sqrt(resid / (np.maximum(n_safe - 1.0, 1.0) * d))
        if extra is None:
            step = sigma <= _STEP_RATIO * delta
            s2 = np.where(step, 1.0, sigma * sigma) / T
        else:
            s2 = sigma * sigma / T + extra
            step = s2 <= (_STEP_RATIO * delta) ** 2
            s2 = np.where(step, 1.0, s2)
    s = np.sqrt(s2)
    p = (full & (estimate <= delta - _one_radius(d) * s)).astype(float)
    band = full & ~step & (p == 0.0) & (estimate < delta + _Z_ZERO * s)
    if band.any():
        s2_band = s2 if np.ndim(s2) == 0 else s2[band]
        if d == 1:
            # ncx2 with one degree of freedom: |N(m, s^2)| within delta,
            # two normal CDFs (what the scalar path computes too).
            sb, eb = np.sqrt(s2_band), estimate[band]
            value = special.ndtr((delta - eb) / sb) - special.ndtr(
                (-delta - eb) / sb)
        else:
            with np.errstate(over="ignore", invalid="ignore"):
                value = special.chndtr(delta * delta / s2_band, d,
                                       mean_sq[band] / s2_band)
        p[band] = np.clip(np.nan_to_num(value, nan=0.0), 0.0, 1.0)
    if np.ndim(step):
        p = np.where(step & full, (estimate <= delta).astype(float), p)
    return p, estimate

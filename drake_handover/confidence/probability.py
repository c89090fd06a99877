"""The confidence criterion of Section III: P(||x^ - x^e|| <= delta), eq. (8).

Pure numpy/scipy (no Drake).  `probability_from_sums` is the one formula
of P, for one window from its running sums: the windows of
`drake_handover.confidence.windows` call it, one window in the Drake
estimators (`ScalarWindow`) and n windows in the vectorised Monte Carlo
(`WindowBank`).  This is the file to open to change the confidence model.

Reading of the paper (docs/paper_reading.md):

* Eqs. (5)-(6) have garbled exponents.  For i.i.d. Gaussian noise per axis the
  relative noise eps~ = eps - eps^e has per-axis std sigma~ = sqrt(sigma^2 +
  sigma_e^2), and ||eps~|| / sigma~ ~ chi_d with mean m_d = sqrt(2)
  Gamma((d+1)/2) / Gamma(d/2) and variance d - m_d^2 (`chi_mean`).
* Eq. (8) names a probability but not how to compute it.  Three models:

  - ``paper_normal``: mu~, Sigma~ are the sample mean and variance of the T_k
    measured distances r_k = ||x_k - x^e_k||; P = Phi((delta - mu~)/sqrt(Sigma~)).
  - ``paper_chi``: r = loc + scale * chi_d, loc and scale moment-matched to
    (mu~, Sigma~); P = chi_d.cdf((delta - loc) / scale).
  - ``posterior`` (default): average the relative *vectors*,
    m = mean_k (x_k - x^e_k) (averaging norms leaves a bias sigma~ m_d that
    never shrinks).  Under a flat prior Delta | data ~ N(m, sigma~^2/T_k I), so
    P(||Delta|| <= delta) = ncx2.cdf(T_k delta^2 / sigma~^2, d,
    T_k ||m||^2 / sigma~^2), exact for Delta constant over the window.
    sigma~ is known (the calibrated sensors) or estimated from the window's
    pooled sample covariance, sigma^2 = tr(S) / d, which we require T_k > d for.
    Which one is the scenario's rule, `noise_std_for`, the same for every job.
    ncx2 is evaluated only where P is neither 0 nor 1 in double precision
    (a proven band of ||m||, next to `_Z_ZERO`).

* The window holds the last T_k *valid* samples: a NaN or invalid sample is
  skipped, never zero-filled.  A window that is not full reports P *held*
  at its last full-window value (0 before the first), so that neither a
  dropout nor a restarted window counts as evidence either way.  With
  ``max_gap`` > 0, a window whose newest sample is ``max_gap`` updates old
  is stale: it is emptied (P still held) and refills from fresh samples.
  With ``drift_var`` > 0 (the staleness law, `inflated_variance`) nothing
  is emptied: the estimate's variance grows with the age of the newest
  accepted sample.  An optional
  gate rejects a sample whose relative vector lies more than k sigma~ from the
  window's component-wise median (Fig. 5: occlusion also gives *wrong*
  samples).  If ceil(T_k / 2) samples in a row are rejected, the world has
  moved rather than the sensor lied: the window restarts from those
  rejected samples (kept in the state, `windows.state_layout` "streak").
* T_k itself may be sized by the evidence it needs (`evidence_window`).
* sigma~ = 0 is allowed: P becomes the step 1[distance <= delta], computed
  without any division by zero.

Per-sample updates are O(1): a ring buffer with running sums of x, ||x||^2,
||x|| and ||x||^2 (norms), re-summed exactly from the buffer every T_k pushes
(amortised O(1)), so the sums cannot drift however long the run.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy import special

from drake_handover.errors import fail
from drake_handover.confidence.rules import check_thresholds  # noqa: F401 (re-export)

#: The registry of the confidence models (`rule.model`, `ConfidenceParams.
#: model`; the scenario's validation reads it): the windows' models of this
#: file (drake_handover.confidence.windows) and the motion-compensated one
#: of trend.py.
MODELS = ("paper_normal", "paper_chi", "posterior", "trend")
#: The models `probability_from_sums` computes (all but trend).
PROBABILITY_MODELS = MODELS[:3]
#: The registry of the per-pad contact distances (`confidence.distance`)
#: and the dimension d of each one's relative vector: point, the pad to its
#: grab point (d = 3); normal_gap, the signed gap along the face's normal
#: (d = 1).
DISTANCES = {"point": 3, "normal_gap": 1}

# Below this ratio sigma~/delta the probability is the exact step function
# (the ncx2 arguments would overflow long before sigma~ reaches 0).
_STEP_RATIO = 1e-9
# The posterior P (eq. (8)) is exactly 0 or 1 in double precision outside a
# band of ||m||, with s = sigma~ / sqrt(T_k) and Z ~ N(0, I_d):
# * P = P(||s Z + m|| <= delta) <= Phi(-(||m|| - delta) / s)
#   <= exp(-z^2 / 2) / 2 with z = (||m|| - delta) / s; for z >= _Z_ZERO that
#   is <= 2^-1100, far below the least subnormal 2^-1074: P is 0.
# * 1 - P <= P(||Z|| > r), r = (delta - ||m||) / s (triangle inequality),
#   and P(||Z|| > r) <= 2^-70 for r >= _one_radius(d): d = 1,
#   2 Phi(-r) <= 2 phi(r) / r (Mills' ratio); d > 1, r^2 >= d + 2 sqrt(d u)
#   + 2 u with u = 70 ln 2 (Laurent & Massart 2000, Lemma 1).  2^-70 is 2^-16
#   of the half-ulp below 1: P is 1.
# Only the windows in the band call special.chndtr (tests/test_confidence.py
# checks chndtr against both bounds on a dense grid).
_Z_ZERO = math.sqrt(2.0 * 1099.0 * math.log(2.0))
_LOG_ONE = -70.0 * math.log(2.0)


@functools.lru_cache(maxsize=None)
def _one_radius(d: int) -> float:
    """r with P(||Z||_d > r) <= 2^-70 (the bound above)."""
    if d > 1:
        u = -_LOG_ONE
        return math.sqrt(d + 2.0 * math.sqrt(d * u) + 2.0 * u)
    lo, hi = 1.0, 40.0     # log(2 phi(r) / r) decreases on r >= 1
    for _ in range(60):
        r = 0.5 * (lo + hi)
        log_tail = math.log(2.0) - 0.5 * r * r - 0.5 * math.log(
            2.0 * math.pi) - math.log(r)
        lo, hi = (r, hi) if log_tail > _LOG_ONE else (lo, r)
    return hi


@dataclass(frozen=True)
class ConfidenceParams:
    """Parameters of the windowed estimator of eq. (8)."""
    #: T_k, the number of valid samples in the window (>= 2).
    window: int
    #: d, the dimension of the relative vector x - x^e (>= 1).
    dim: int
    #: delta, the contact distance threshold (> 0).
    delta: float
    #: One of MODELS.
    model: str = "posterior"
    #: sigma~, the per-axis std of the relative noise (>= 0); None estimates
    #: it from the window (needs window > dim).
    noise_std: Optional[float] = None
    #: k of the median outlier gate (>= 0; 0 disables it).
    outlier_gate: float = 0.0
    #: Updates without a valid sample after which the window is stale and
    #: emptied (P held); 0 never.
    max_gap: int = 0
    #: model "trend" only: its own window length (>= 3); None = window.
    trend_window: Optional[int] = None
    #: q, the variance (m^2) the true distance gains per update without a
    #: valid sample (a random walk, `inflated_variance`); 0: none.
    drift_var: float = 0.0
    #: model "posterior", d = 1 only: > 0 makes the contact set of a signed
    #: relative x the interval [-delta, delta_in] (a pad pressing into its
    #: face by up to delta_in is in contact) instead of |x| <= delta; 0:
    #: symmetric.  The paper models read norms and ignore it.
    delta_in: float = 0.0

    def __post_init__(self):
        if not isinstance(self.window, (int, np.integer)) or self.window < 2:
            fail("window (T_k)", self.window, "an integer >= 2")
        if not isinstance(self.dim, (int, np.integer)) or self.dim < 1:
            fail("dim (d)", self.dim, "an integer >= 1")
        if not (self.delta > 0 and math.isfinite(self.delta)):
            fail("delta", self.delta, "a finite number > 0")
        if self.model not in MODELS:
            fail("model", self.model, ", ".join(MODELS))
        if self.noise_std is not None and not (
                self.noise_std >= 0 and math.isfinite(self.noise_std)):
            fail("noise_std (sigma)", self.noise_std, "a finite number >= 0")
        if self.noise_std is None and self.window <= self.dim:
            fail("window (T_k)", self.window,
                  f"> dim = {self.dim} when noise_std is estimated")
        if not (self.outlier_gate >= 0 and math.isfinite(self.outlier_gate)):
            fail("outlier_gate", self.outlier_gate, "a finite number >= 0")
        if not isinstance(self.max_gap, (int, np.integer)) or self.max_gap < 0:
            fail("max_gap", self.max_gap, "an integer >= 0")
        if self.trend_window is not None and not (
                isinstance(self.trend_window, (int, np.integer))
                and self.trend_window >= 3):
            fail("trend_window", self.trend_window, "an integer >= 3")
        if self.model == "trend" and self.max_gap > 0:
            fail("max_gap", self.max_gap,
                 "0 with model trend (it has no staleness rule)")
        if not (self.delta_in >= 0 and math.isfinite(self.delta_in)):
            fail("delta_in", self.delta_in, "a finite number >= 0")
        if self.delta_in > 0 and self.dim != 1:
            fail("delta_in", self.delta_in, "0 when dim != 1")
        if self.delta_in > 0 and self.model == "trend":
            fail("delta_in", self.delta_in, "0 with model trend")
        if not (self.drift_var >= 0 and math.isfinite(self.drift_var)):
            fail("drift_var", self.drift_var, "a finite number >= 0")
        if self.model == "trend" and self.drift_var > 0:
            fail("drift_var", self.drift_var,
                 "0 with model trend (it has no staleness rule)")


def evidence_window(window: int, ratio: float, sigma: float | None,
                    delta: float) -> int:
    """T_k sized by the evidence it needs: the least T >= `window` whose
    window mean's std s = sigma~ / sqrt(T) is at most delta / ratio,
    T = max(window, ceil((ratio sigma~ / delta)^2)); `window` when ratio
    is 0 or sigma~ is estimated (None).  With d = 1 and a distance that
    is 0, P of eq. (8) is 2 Phi(ratio) - 1, and P > delta_p needs the
    window mean within delta (1 - z / ratio) of 0 (z the delta_p
    quantile), at every sigma~: the same operating point in metres."""
    if ratio <= 0 or sigma is None:
        return int(window)
    need = (ratio * float(sigma) / float(delta)) ** 2
    return max(int(window), int(math.ceil(need - 1e-9)))


def inflated_variance(base_var, gap, drift_var: float):
    """The staleness law: the distance estimate's variance after `gap`
    updates without a valid sample, base_var + gap q.  The window's
    evidence is about the time of its newest sample; the true distance
    then walks as a random walk of variance q per update, so
    Delta_now | data ~ N(m, s^2 + gap q).  P of a window in contact thus
    decays toward 0 only as the walk's spread passes the contact set's
    width w (2 delta, or delta + delta_in: 2 Phi(w / 2s) - 1 <= 0.01 needs
    s >= 40 w), and can never rise above delta_p without a fresh sample
    (P <= 2 Phi(w / 2s) - 1, decreasing in s)."""
    return base_var + gap * drift_var


def relative_noise_std(sigma_system: float, sigma_agent: float) -> float:
    """sigma~ of eps - eps^e for independent per-axis noises (eqs. (5)-(6),
    docs/paper_reading.md)."""
    if sigma_system < 0 or sigma_agent < 0:
        fail("sigma", min(sigma_system, sigma_agent), ">= 0")
    return math.hypot(sigma_system, sigma_agent)


def noise_std_for(confidence, derived_sigma: float) -> float | None:
    """sigma~ of the estimator, the one rule for every job: the scenario's
    confidence.noise_std if set; else None (estimate it from the window) if
    confidence.estimate_noise; else `derived_sigma`, the job's value from its
    sensors' noise (`relative_noise_std`)."""
    if confidence.noise_std is not None:
        return float(confidence.noise_std)
    if confidence.estimate_noise:
        return None
    return float(derived_sigma)


def chi_mean(d: int) -> float:
    """m_d = E[chi_d] = sqrt(2) Gamma((d+1)/2) / Gamma(d/2), the corrected
    E||eps~|| / sigma~ of eq. (5)."""
    return math.sqrt(2.0) * math.exp(special.gammaln((d + 1) / 2.0)
                                     - special.gammaln(d / 2.0))


_SQRT1_2 = math.sqrt(0.5)


def _ndtr(x: float) -> float:
    """Phi(x) in plain floats (scipy's ndtr is erfc-based the same way)."""
    return 0.5 * math.erfc(-x * _SQRT1_2)


def probability_from_sums(params: ConfidenceParams, count: int, sum_x,
                          sum_x2: float, sum_r: float,
                          gap: int = 0) -> tuple[float, float]:
    """P of eq. (8) and the distance estimate of one window, from its sums,
    in plain Python floats: count, sum_x (d floats) = sum of the relative
    vectors, sum_x2 = sum of ||x||^2, sum_r = sum of ||x||; gap, the
    updates since the newest valid sample (with params.drift_var > 0 the
    estimate's variance is inflated by the staleness law,
    `inflated_variance`).  Returns (P, estimate): P = 0 while count < T_k,
    the estimate NaN while the window is empty.  The models (module doc):
    ``posterior``, ||m|| with ncx2 (two normal CDFs for d = 1, an interval
    for delta_in > 0) only inside the band where P is neither 0 nor 1;
    ``paper_normal`` and ``paper_chi`` on the mean and variance of the
    distances."""
    T, d, delta = params.window, params.dim, params.delta
    if count == 0:
        return 0.0, math.nan
    extra = (inflated_variance(0.0, gap, params.drift_var)
             if gap and params.drift_var > 0 else 0.0)
    mean_sq = 0
    for s in sum_x:
        mean_sq += s * s
    mean_sq = mean_sq / (count * count)
    if params.model == "posterior" and params.delta_in > 0:
        # P(-delta <= Delta <= delta_in) (the interval model).
        estimate = math.sqrt(mean_sq)
        m = sum_x[0] / count
        if params.noise_std is not None:
            s2 = float(params.noise_std) ** 2 / T + extra
        else:
            resid = max(sum_x2 - count * mean_sq, 0.0)
            s2 = resid / max(count - 1, 1) / T + extra
        s = math.sqrt(s2)
        if s <= _STEP_RATIO * delta:
            p = 1.0 if -delta <= m <= params.delta_in else 0.0
        else:
            # Phi(b) - Phi(a) (`_ndtr` written out).
            p = (0.5 * math.erfc(-((params.delta_in - m) / s) * _SQRT1_2)
                 - 0.5 * math.erfc(-((-delta - m) / s) * _SQRT1_2))
    elif params.model == "posterior":
        estimate = math.sqrt(mean_sq)
        if params.noise_std is not None:
            sigma = float(params.noise_std)
        else:
            resid = max(sum_x2 - count * mean_sq, 0.0)
            sigma = math.sqrt(resid / (max(count - 1, 1) * d))
        s2 = sigma * sigma / T + extra
        if (sigma <= _STEP_RATIO * delta if extra == 0.0
                else s2 <= (_STEP_RATIO * delta) ** 2):
            p = 1.0 if estimate <= delta else 0.0
        else:
            s = math.sqrt(s2)
            if count < T or estimate >= delta + _Z_ZERO * s:
                p = 0.0      # the band's bound (_Z_ZERO)
            elif estimate <= delta - _one_radius(d) * s:
                p = 1.0
            elif d == 1:
                p = (_ndtr((delta - estimate) / s)
                     - _ndtr((-delta - estimate) / s))
            else:
                p = float(special.chndtr(delta * delta / s2, d,
                                         mean_sq / s2))
    else:
        mu = sum_r / count
        var = max(sum_x2 - count * mu * mu, 0.0) / max(count - 1, 1) + extra
        std = math.sqrt(var)
        estimate = mu
        if std <= _STEP_RATIO * delta:
            p = 1.0 if mu <= delta else 0.0
        elif params.model == "paper_normal":
            p = float(special.ndtr((delta - mu) / std))
        else:
            md = chi_mean(d)
            scale = std / math.sqrt(max(d - md * md, 1e-300))
            z = max((delta - (mu - scale * md)) / scale, 0.0)
            p = float(special.gammainc(d / 2.0, 0.5 * z * z))
    if count < T or not math.isfinite(p):
        p = 0.0
    return min(max(p, 0.0), 1.0), estimate


def window_probability(rel, params: ConfidenceParams) -> np.ndarray:
    """Batch API: P of eq. (8) for complete windows.

    rel has shape (..., T_k, d): any number of windows, each the T_k samples
    of the relative vector.  Rows with a NaN are treated as invalid; a window
    with fewer than T_k valid rows has P = 0 (the outlier gate, which depends
    on the order of arrival, is not applied here).  Returns shape (...).
    """
    rel = np.asarray(rel, dtype=float)
    T, d = params.window, params.dim
    if rel.ndim < 2 or rel.shape[-2:] != (T, d):
        raise ValueError(f"rel has shape {rel.shape}; allowed: (..., {T}, {d})")
    lead = rel.shape[:-2]
    x = rel.reshape(-1, T, d)
    ok = np.all(np.isfinite(x), axis=2)
    x = np.where(ok[:, :, None], x, 0.0)
    r2 = np.einsum("ktd,ktd->kt", x, x)
    p = [probability_from_sums(params, c, sx, s2, sr)[0]
         for c, sx, s2, sr in zip(ok.sum(axis=1).tolist(),
                                  x.sum(axis=1).tolist(),
                                  r2.sum(axis=1).tolist(),
                                  np.sqrt(r2).sum(axis=1).tolist())]
    return np.array(p).reshape(lead)

"""The confidence criterion of Section III: P(||x^ - x^e|| <= delta), eq. (8).

Pure numpy/scipy (no Drake).  Everything is vectorised over `n` independent
windows, so that the Drake `ConfidenceEstimator` (n = 1) and the vectorised
Monte Carlo (n = seeds) call the very same code.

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
  skipped, never zero-filled, and P = 0 until the window is full.  An optional
  gate rejects a sample whose relative vector lies more than k sigma~ from the
  window's component-wise median (Fig. 5: occlusion also gives *wrong*
  samples).  If ceil(T_k / 2) samples in a row are rejected, the world has
  moved rather than the sensor lied: the window restarts from the new samples.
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
from drake_handover.rules import check_thresholds  # noqa: F401 (re-export)

PROBABILITY_MODELS = ("paper_normal", "paper_chi", "posterior")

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
    #: One of PROBABILITY_MODELS.
    model: str = "posterior"
    #: sigma~, the per-axis std of the relative noise (>= 0); None estimates
    #: it from the window (needs window > dim).
    noise_std: Optional[float] = None
    #: k of the median outlier gate (>= 0; 0 disables it).
    outlier_gate: float = 0.0

    def __post_init__(self):
        if not isinstance(self.window, (int, np.integer)) or self.window < 2:
            fail("window (T_k)", self.window, "an integer >= 2")
        if not isinstance(self.dim, (int, np.integer)) or self.dim < 1:
            fail("dim (d)", self.dim, "an integer >= 1")
        if not (self.delta > 0 and math.isfinite(self.delta)):
            fail("delta", self.delta, "a finite number > 0")
        if self.model not in PROBABILITY_MODELS:
            fail("model", self.model, ", ".join(PROBABILITY_MODELS))
        if self.noise_std is not None and not (
                self.noise_std >= 0 and math.isfinite(self.noise_std)):
            fail("noise_std (sigma)", self.noise_std, "a finite number >= 0")
        if self.noise_std is None and self.window <= self.dim:
            fail("window (T_k)", self.window,
                  f"> dim = {self.dim} when noise_std is estimated")
        if not (self.outlier_gate >= 0 and math.isfinite(self.outlier_gate)):
            fail("outlier_gate", self.outlier_gate, "a finite number >= 0")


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


def probability_from_sums(params: ConfidenceParams, count, sum_x, sum_x2,
                          sum_r, sum_r2) -> tuple[np.ndarray, np.ndarray]:
    """P of eq. (8) and the distance estimate, from a window's sums.

    count (n,), sum_x (n, d) = sum of relative vectors, sum_x2 (n,) = sum of
    ||x||^2, sum_r (n,) = sum of ||x||, sum_r2 (n,) = sum of ||x||^2 (same as
    sum_x2; kept apart for clarity of the two families).  Returns
    (probability (n,), estimated_distance (n,)); P = 0 where count < T_k.
    """
    T, d, delta = params.window, params.dim, params.delta
    count = np.asarray(count, dtype=float)
    full = count >= T
    n_safe = np.maximum(count, 1.0)
    mean = sum_x / n_safe[:, None]
    mean_sq = np.einsum("ij,ij->i", mean, mean)
    if params.model == "posterior":
        p, estimate = _posterior(params, full, mean_sq, n_safe, sum_x2)
        return p, np.where(count > 0, estimate, np.nan)
    mu = sum_r / n_safe
    var = np.maximum(sum_r2 - n_safe * mu * mu, 0.0) / np.maximum(
        n_safe - 1.0, 1.0)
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


def _posterior(params: ConfidenceParams, full, mean_sq, n_safe, sum_x2):
    """The posterior model's (P, ||m||); ncx2 only inside the band of ||m||
    where P is neither 0 nor 1 (bounds above `_one_radius`)."""
    T, d, delta = params.window, params.dim, params.delta
    estimate = np.sqrt(mean_sq)
    if params.noise_std is not None:
        # One sigma~ for every window: scalar arithmetic, same values.
        sigma = float(params.noise_std)
        if sigma <= _STEP_RATIO * delta:
            return (full & (estimate <= delta)).astype(float), estimate
        s2 = sigma * sigma / T
        step = np.False_
    else:
        resid = np.maximum(sum_x2 - n_safe * mean_sq, 0.0)
        sigma = np.sqrt(resid / (np.maximum(n_safe - 1.0, 1.0) * d))
        step = sigma <= _STEP_RATIO * delta
        s2 = np.where(step, 1.0, sigma * sigma) / T
    s = np.sqrt(s2)
    p = (full & (estimate <= delta - _one_radius(d) * s)).astype(float)
    band = full & ~step & (p == 0.0) & (estimate < delta + _Z_ZERO * s)
    if band.any():
        s2_band = s2 if np.ndim(s2) == 0 else s2[band]
        with np.errstate(over="ignore", invalid="ignore"):
            value = special.chndtr(delta * delta / s2_band, d,
                                   mean_sq[band] / s2_band)
        p[band] = np.clip(np.nan_to_num(value, nan=0.0), 0.0, 1.0)
    if np.ndim(step):
        p = np.where(step & full, (estimate <= delta).astype(float), p)
    return p, estimate


def state_layout(params: ConfidenceParams) -> dict[str, slice]:
    """The named slices of one window's flat state (the ConfidenceEstimator's
    discrete state): buf (T_k * d, the ring), sum_x (d), sum_x2, sum_r,
    sum_r2, count, head, since_resum, rejected, last_distance (the measured
    distance), probability, estimate."""
    T, d = params.window, params.dim
    layout, offset = {}, 0
    for name, size in (("buf", T * d), ("sum_x", d), ("sum_x2", 1),
                       ("sum_r", 1), ("sum_r2", 1), ("count", 1),
                       ("head", 1), ("since_resum", 1), ("rejected", 1),
                       ("last_distance", 1), ("probability", 1),
                       ("estimate", 1)):
        layout[name] = slice(offset, offset + size)
        offset += size
    return layout


class WindowBank:
    """n independent windows of the last T_k valid relative vectors.

    `update` is O(1) per window (plus O(T_k) when the outlier gate is on, for
    the median).  The state of window i is a flat float vector
    (`get_state` / `set_state`), so that a Drake system can keep it in its
    discrete state.
    """

    def __init__(self, params: ConfidenceParams, n: int = 1,
                 with_probability: bool = True):
        if n < 1:
            fail("n (windows)", n, ">= 1")
        self.params = params
        self.n = int(n)
        # False: `update` keeps only the window and measured_distance (what
        # the distance rules read); probability stays 0, the estimate NaN.
        self.with_probability = bool(with_probability)
        T = params.window
        self._layout = state_layout(params)
        self._size = self._layout["estimate"].stop
        self._gate_streak = int(math.ceil(T / 2.0))
        self._rows = np.arange(self.n)
        self.reset()

    # -- state -------------------------------------------------------------
    def reset(self) -> None:
        T, d, n = self.params.window, self.params.dim, self.n
        self.buf = np.zeros((n, T, d))
        self.sum_x = np.zeros((n, d))
        self.sum_x2 = np.zeros(n)
        self.sum_r = np.zeros(n)
        self.sum_r2 = np.zeros(n)
        self.count = np.zeros(n, dtype=np.int64)
        self.head = np.zeros(n, dtype=np.int64)
        self.since_resum = np.zeros(n, dtype=np.int64)
        self.rejected = np.zeros(n, dtype=np.int64)
        self.measured_distance = np.full(n, np.nan)
        self.probability = np.zeros(n)
        self.estimated_distance = np.full(n, np.nan)

    def state_size(self) -> int:
        """Length of one window's flat state vector."""
        return self._size

    def get_state(self, i: int = 0) -> np.ndarray:
        """Window i as a flat float vector."""
        v = np.empty(self._size)
        L = self._layout
        v[L["buf"]] = self.buf[i].ravel()
        v[L["sum_x"]] = self.sum_x[i]
        v[L["sum_x2"]] = self.sum_x2[i]
        v[L["sum_r"]] = self.sum_r[i]
        v[L["sum_r2"]] = self.sum_r2[i]
        v[L["count"]] = self.count[i]
        v[L["head"]] = self.head[i]
        v[L["since_resum"]] = self.since_resum[i]
        v[L["rejected"]] = self.rejected[i]
        v[L["last_distance"]] = self.measured_distance[i]
        v[L["probability"]] = self.probability[i]
        v[L["estimate"]] = self.estimated_distance[i]
        return v

    def set_state(self, v, i: int = 0) -> None:
        """Load window i from a flat vector made by `get_state`."""
        v = np.asarray(v, dtype=float)
        if v.shape != (self._size,):
            raise ValueError(f"state has shape {v.shape}; allowed: "
                             f"({self._size},)")
        L = self._layout
        T, d = self.params.window, self.params.dim
        self.buf[i] = v[L["buf"]].reshape(T, d)
        self.sum_x[i] = v[L["sum_x"]]
        self.sum_x2[i] = v[L["sum_x2"]][0]
        self.sum_r[i] = v[L["sum_r"]][0]
        self.sum_r2[i] = v[L["sum_r2"]][0]
        self.count[i] = int(v[L["count"]][0])
        self.head[i] = int(v[L["head"]][0])
        self.since_resum[i] = int(v[L["since_resum"]][0])
        self.rejected[i] = int(v[L["rejected"]][0])
        self.measured_distance[i] = v[L["last_distance"]][0]
        self.probability[i] = v[L["probability"]][0]
        self.estimated_distance[i] = v[L["estimate"]][0]

    # -- derived -----------------------------------------------------------
    @property
    def full(self) -> np.ndarray:
        return self.count >= self.params.window

    @property
    def mean_vector(self) -> np.ndarray:
        """(n, d) window-mean relative vector (zeros for an empty window)."""
        return self.sum_x / np.maximum(self.count, 1)[:, None]

    # -- update ------------------------------------------------------------
    def update(self, rel, valid=None) -> None:
        """Push one sample per window: rel (n, d), or (d,) when n == 1;
        valid (n,) bools (default all).  NaN rows and invalid ones are
        skipped; then P and the distance estimate are refreshed."""
        p = self.params
        d = p.dim
        rel = np.asarray(rel, dtype=float)
        if rel.ndim == 1:
            rel = rel.reshape(1, -1)
        if rel.shape != (self.n, d):
            raise ValueError(f"rel has shape {rel.shape}; allowed: "
                             f"({self.n}, {d})")
        ok = np.all(np.isfinite(rel), axis=1)
        if valid is not None:
            ok &= np.asarray(valid, dtype=bool).reshape(self.n)
        if p.outlier_gate > 0 and ok.any():
            ok = self._gate(rel, ok)
        idx = np.nonzero(ok)[0]
        if idx.size == self.n:
            self._push_all(rel)
        elif idx.size:
            self._push(idx, rel[idx])
        if not self.with_probability:
            return
        self.probability, self.estimated_distance = probability_from_sums(
            p, self.count, self.sum_x, self.sum_x2, self.sum_r, self.sum_r2)

    def _push_all(self, x) -> None:
        """`_push` into every window at once: whole arrays, no index lists
        (the same arithmetic)."""
        T = self.params.window
        r2 = np.einsum("ij,ij->i", x, x)
        r = np.sqrt(r2)
        self.measured_distance = r
        h = self.head
        # Windows pushed in step share one head: a slice, not a gather.
        at = (slice(None), int(h[0])) if (h == h[0]).all() else \
            (self._rows, h)
        old = np.where((self.count >= T)[:, None], self.buf[at], 0.0)
        old_r2 = np.einsum("ij,ij->i", old, old)
        self.buf[at] = x
        self.sum_x += x - old
        self.sum_x2 += r2 - old_r2
        self.sum_r += r - np.sqrt(old_r2)
        self.sum_r2 += r2 - old_r2
        self.head = (h + 1) % T
        self.count = np.minimum(self.count + 1, T)
        self.since_resum += 1
        due = np.nonzero(self.since_resum >= T)[0]
        if due.size:
            self._resum(due)

    def _push(self, idx, x) -> None:
        T = self.params.window
        r2 = np.einsum("ij,ij->i", x, x)
        r = np.sqrt(r2)
        self.measured_distance[idx] = r
        h = self.head[idx]
        full = self.count[idx] >= T
        old = self.buf[idx, h]                        # (k, d)
        old = np.where(full[:, None], old, 0.0)
        old_r2 = np.einsum("ij,ij->i", old, old)
        self.buf[idx, h] = x
        self.sum_x[idx] += x - old
        self.sum_x2[idx] += r2 - old_r2
        self.sum_r[idx] += r - np.sqrt(old_r2)
        self.sum_r2[idx] += r2 - old_r2
        self.head[idx] = (h + 1) % T
        self.count[idx] = np.minimum(self.count[idx] + 1, T)
        self.since_resum[idx] += 1
        due = idx[self.since_resum[idx] >= T]
        if due.size:
            self._resum(due)

    def _resum(self, idx) -> None:
        """Exact sums from the buffer: keeps the running sums from drifting."""
        T = self.params.window
        c = self.count[idx]
        rows = np.arange(T)[None, :] < c[:, None]            # (k, T)
        b = self.buf[idx] * rows[:, :, None]
        r2 = np.einsum("ktd,ktd->kt", b, b)
        self.sum_x[idx] = b.sum(axis=1)
        self.sum_x2[idx] = r2.sum(axis=1)
        self.sum_r[idx] = np.sqrt(r2).sum(axis=1)
        self.sum_r2[idx] = self.sum_x2[idx]
        self.since_resum[idx] = 0

    def _gate(self, rel, ok) -> np.ndarray:
        """The median outlier gate (only on full windows)."""
        p = self.params
        T, d = p.window, p.dim
        check = np.nonzero(ok & (self.count >= T))[0]
        if not check.size:
            return ok
        med = np.median(self.buf[check], axis=1)              # (k, d)
        if p.noise_std is not None:
            sigma = np.full(check.size, float(p.noise_std))
        else:
            m = self.sum_x[check] / T
            resid = np.maximum(self.sum_x2[check]
                               - T * np.einsum("ij,ij->i", m, m), 0.0)
            sigma = np.sqrt(resid / ((T - 1) * d))
        radius = p.outlier_gate * np.maximum(sigma, 1e-12)
        dist = np.linalg.norm(rel[check] - med, axis=1)
        bad = dist > radius
        ok = ok.copy()
        ok[check[bad]] = False
        self.rejected[check[bad]] += 1
        self.rejected[check[~bad]] = 0
        restart = check[self.rejected[check] >= self._gate_streak]
        if restart.size:
            # The world moved: start a new window from this sample on.
            self.count[restart] = 0
            self.head[restart] = 0
            self.buf[restart] = 0.0
            self.sum_x[restart] = 0.0
            self.sum_x2[restart] = 0.0
            self.sum_r[restart] = 0.0
            self.sum_r2[restart] = 0.0
            self.since_resum[restart] = 0
            self.rejected[restart] = 0
            ok[restart] = True
        return ok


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
    p, _ = probability_from_sums(params, ok.sum(axis=1), x.sum(axis=1),
                                 r2.sum(axis=1), np.sqrt(r2).sum(axis=1),
                                 r2.sum(axis=1))
    return p.reshape(lead)


def _probability_scalar(params: ConfidenceParams, count: int, sum_x,
                        sum_x2: float, sum_r: float) -> tuple[float, float]:
    """`probability_from_sums` for one window, in plain Python floats (the
    scalar path: the same formulas without numpy's per-call overhead)."""
    T, d, delta = params.window, params.dim, params.delta
    if count == 0:
        return 0.0, math.nan
    mean_sq = sum(s * s for s in sum_x) / (count * count)
    if params.model == "posterior":
        estimate = math.sqrt(mean_sq)
        if params.noise_std is not None:
            sigma = float(params.noise_std)
        else:
            resid = max(sum_x2 - count * mean_sq, 0.0)
            sigma = math.sqrt(resid / (max(count - 1, 1) * d))
        if sigma <= _STEP_RATIO * delta:
            p = 1.0 if estimate <= delta else 0.0
        else:
            s2 = sigma * sigma / T
            p = float(special.chndtr(delta * delta / s2, d, mean_sq / s2))
    else:
        mu = sum_r / count
        var = max(sum_x2 - count * mu * mu, 0.0) / max(count - 1, 1)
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


class ScalarWindow:
    """One window (the scalar path), in plain Python floats.

    The same semantics as `WindowBank(params, n=1)` and the same flat state
    layout (`get_state` / `set_state` are interchangeable), at a fraction of
    numpy's per-call overhead: this is what the Drake `ConfidenceEstimator`
    runs at every sensor sample.
    """

    def __init__(self, params: ConfidenceParams):
        self.params = params
        self._size = state_layout(params)["estimate"].stop
        self._gate_streak = int(math.ceil(params.window / 2.0))
        self.reset()

    def reset(self) -> None:
        T, d = self.params.window, self.params.dim
        self.buf = [[0.0] * d for _ in range(T)]
        self.sum_x = [0.0] * d
        self.sum_x2 = 0.0
        self.sum_r = 0.0
        self.count = 0
        self.head = 0
        self.since_resum = 0
        self.rejected = 0
        self.measured_distance = math.nan
        self.probability = 0.0
        self.estimated_distance = math.nan

    def state_size(self) -> int:
        return self._size

    def get_state(self) -> np.ndarray:
        """The flat state, in `WindowBank`'s layout."""
        flat = [v for row in self.buf for v in row]
        flat += self.sum_x
        flat += [self.sum_x2, self.sum_r, self.sum_x2, float(self.count),
                 float(self.head), float(self.since_resum),
                 float(self.rejected), self.measured_distance,
                 self.probability, self.estimated_distance]
        return np.array(flat)

    def set_state(self, v) -> None:
        """Load a flat state made by `get_state` (or `WindowBank`)."""
        T, d = self.params.window, self.params.dim
        v = v.tolist() if isinstance(v, np.ndarray) else list(v)
        if len(v) != self._size:
            raise ValueError(f"state has {len(v)} entries; allowed: "
                             f"{self._size}")
        self.buf = [v[k * d:(k + 1) * d] for k in range(T)]
        o = T * d
        self.sum_x = v[o:o + d]
        (self.sum_x2, self.sum_r, _, count, head, since, rejected,
         self.measured_distance, self.probability,
         self.estimated_distance) = v[o + d:]
        self.count, self.head = int(count), int(head)
        self.since_resum, self.rejected = int(since), int(rejected)

    @property
    def full(self) -> bool:
        return self.count >= self.params.window

    @property
    def mean_vector(self) -> np.ndarray:
        return np.asarray(self.sum_x) / max(self.count, 1)

    def update(self, rel, valid: bool = True) -> None:
        """Push one sample (d,); skipped when invalid or not finite."""
        if isinstance(rel, np.ndarray):
            x = rel.ravel().tolist()
        else:
            x = [float(v) for v in np.ravel(rel)]
        if len(x) != self.params.dim:
            raise ValueError(f"rel has {len(x)} entries; allowed: "
                             f"{self.params.dim}")
        ok = bool(valid) and all(math.isfinite(v) for v in x)
        if ok and self.params.outlier_gate > 0:
            ok = self._gate(x)
        if ok:
            self._push(x)
        self.probability, self.estimated_distance = _probability_scalar(
            self.params, self.count, self.sum_x, self.sum_x2, self.sum_r)

    def _push(self, x) -> None:
        T = self.params.window
        r2 = sum(v * v for v in x)
        r = math.sqrt(r2)
        self.measured_distance = r
        if self.count >= T:
            old = self.buf[self.head]
            o2 = sum(v * v for v in old)
            self.sum_x = [s + a - b for s, a, b in zip(self.sum_x, x, old)]
            self.sum_x2 += r2 - o2
            self.sum_r += r - math.sqrt(o2)
        else:
            self.sum_x = [s + a for s, a in zip(self.sum_x, x)]
            self.sum_x2 += r2
            self.sum_r += r
            self.count += 1
        self.buf[self.head] = x
        self.head = (self.head + 1) % T
        self.since_resum += 1
        if self.since_resum >= T:
            rows = self.buf[:self.count]
            self.sum_x = [sum(col) for col in zip(*rows)]
            norms2 = [sum(v * v for v in row) for row in rows]
            self.sum_x2 = sum(norms2)
            self.sum_r = sum(math.sqrt(v) for v in norms2)
            self.since_resum = 0

    def _gate(self, x) -> bool:
        p = self.params
        T, d = p.window, p.dim
        if self.count < T:
            return True
        med = np.median(np.asarray(self.buf), axis=0)
        if p.noise_std is not None:
            sigma = float(p.noise_std)
        else:
            m2 = sum(s * s for s in self.sum_x) / (T * T)
            sigma = math.sqrt(max(self.sum_x2 - T * m2, 0.0) / ((T - 1) * d))
        dist = math.sqrt(sum((a - b) ** 2 for a, b in zip(x, med)))
        if dist <= p.outlier_gate * max(sigma, 1e-12):
            self.rejected = 0
            return True
        self.rejected += 1
        if self.rejected >= self._gate_streak:
            self.reset_window()
            return True
        return False

    def reset_window(self) -> None:
        """Empty the window (keeps nothing but the last measured distance)."""
        last = self.measured_distance
        self.reset()
        self.measured_distance = last

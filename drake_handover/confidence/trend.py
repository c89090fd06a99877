"""A motion-compensated criterion for eq. (8): P for the distance *now*.

The paper's models (and our `posterior`) assume the true relative vector is
constant over the window of T_k samples (Section III; Section V names the
moving case as future work). While the system approaches the agent it is
not: the window mean lags the truth by half a window. This model fits a
straight line per axis to the window's time-stamped relative vectors,

    x_k = a + b (t_k - t*) + eps_k,   eps_k ~ N(0, sigma~^2 I),

by least squares and evaluates it at the evaluation time t* (the newest
sample's time, or later to predict across a known latency). Under a flat
prior, a | data ~ N(a_hat, sigma~^2 v I) with

    v = 1/c + (t* - t_bar)^2 / S_tt,   S_tt = sum_k (t_k - t_bar)^2,

so, exactly as for the posterior model,

    P(||a|| <= delta) = ncx2.cdf(delta^2 / (sigma~^2 v), d,
                                 ||a_hat||^2 / (sigma~^2 v)).

For T equally spaced samples evaluated at the newest one, v = 2(2T - 1) /
(T(T + 1)) ~ 4/T: four times the variance of the window mean, with no lag.
See docs/paper_reading.md.

As a model of `confidence.ConfidenceParams` (``model: trend``, its own
window ``trend_window``), `TrendBank` is the vector path (the 1-D Monte
Carlo) and `ScalarTrendWindow` (one window, the `windows.ScalarWindow`
interface) is what the Drake `ConfidenceEstimator` runs; both keep one flat
state (`trend_layout`).  A window that is not full holds P at its last
full-window value (0 before the first), as the other models do.  Its
outlier gate is a prediction gate (the residual from the window's line,
`TrendBank._gate`), not the median; the staleness rule is not implemented
for this model.

Everything is vectorised over n independent windows, with O(1) running sums
(t, t^2, x, t x, |x|^2 about a per-window reference time, re-summed exactly
from the ring buffer every T pushes). sigma~ is known, or estimated from the
fit's residuals (needs T > 2). Layer: numerics (numpy/scipy only).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy import special

from drake_handover.confidence.probability import _Z_ZERO, _one_radius
from drake_handover.errors import fail
from drake_handover.control.packing import packed_slices

# Below this ratio sigma~ sqrt(v) / delta the probability is the exact step.
_STEP_RATIO = 1e-9


@dataclass(frozen=True)
class TrendParams:
    """Parameters of the motion-compensated window."""
    #: The number of valid samples in the window (>= 3).
    window: int
    #: d, the dimension of the relative vector (>= 1).
    dim: int
    #: delta, the contact distance threshold (> 0).
    delta: float
    #: sigma~, the per-axis std of the relative noise (>= 0); None estimates
    #: it from the fit's residuals.
    noise_std: Optional[float] = None
    #: k of the prediction gate (>= 0; 0 disables it): a sample farther than
    #: k sigma~ sqrt(1 + v) from the full window's line at its time is
    #: rejected; ceil(T / 2) rejections in a row restart the window.
    outlier_gate: float = 0.0

    def __post_init__(self):
        if not isinstance(self.window, (int, np.integer)) or self.window < 3:
            fail("window", self.window, "an integer >= 3")
        if not isinstance(self.dim, (int, np.integer)) or self.dim < 1:
            fail("dim", self.dim, "an integer >= 1")
        if not (self.delta > 0 and math.isfinite(self.delta)):
            fail("delta", self.delta, "a finite number > 0")
        if self.noise_std is not None and not (
                self.noise_std >= 0 and math.isfinite(self.noise_std)):
            fail("noise_std", self.noise_std, "a finite number >= 0")
        if not (self.outlier_gate >= 0 and math.isfinite(self.outlier_gate)):
            fail("outlier_gate", self.outlier_gate, "a finite number >= 0")


def line_fit(count, s_t, s_tt, s_x, s_tx, s_xx, tau_eval):
    """The least-squares line of each window, evaluated at tau_eval.

    All sums are about the window's reference time (tau = t - t_ref):
    count (n,), s_t (n,), s_tt (n,), s_x (n, d), s_tx (n, d), s_xx (n,).
    Returns (a_hat (n, d), v (n,), rss (n,)): the fitted value at tau_eval,
    its variance factor (a_hat ~ N(a, sigma^2 v)) and the residual sum of
    squares. A window whose times do not spread (S_tt ~ 0) is fitted by its
    mean (v = 1/c).
    """
    c = np.maximum(np.asarray(count, dtype=float), 1.0)
    t_bar = s_t / c
    S_tt = np.maximum(s_tt - c * t_bar * t_bar, 0.0)
    x_bar = s_x / c[:, None]
    S_tx = s_tx - t_bar[:, None] * s_x
    flat = S_tt <= 1e-18 * np.maximum(s_tt, 1e-300)
    S_safe = np.where(flat, 1.0, S_tt)
    slope = np.where(flat[:, None], 0.0, S_tx / S_safe[:, None])
    lever = np.asarray(tau_eval, dtype=float) - t_bar
    a_hat = x_bar + slope * lever[..., None]
    v = 1.0 / c + np.where(flat, 0.0, lever * lever / S_safe)
    rss = (s_xx - c * np.einsum("ij,ij->i", x_bar, x_bar)
           - np.where(flat, 0.0, np.einsum("ij,ij->i", slope, S_tx)))
    return a_hat, v, np.maximum(rss, 0.0)


def trend_probability(params: TrendParams, count, a_hat, v, rss):
    """P(||a|| <= delta) and the distance estimate ||a_hat|| (n,) each;
    P = 0 for a window that is not full.  ncx2 is evaluated only where P is
    neither 0 nor 1 in double precision: a_hat ~ N(a, s^2 I) with
    s^2 = sigma~^2 v, so the posterior model's proven band of the estimate
    (`confidence._one_radius`, `_Z_ZERO`, in units of s) holds unchanged."""
    T, d, delta = params.window, params.dim, params.delta
    count = np.asarray(count, dtype=float)
    full = count >= T
    est2 = np.einsum("ij,ij->i", a_hat, a_hat)
    estimate = np.sqrt(est2)
    if params.noise_std is not None:
        sigma = float(params.noise_std)
    else:
        sigma = np.sqrt(rss / (np.maximum(count - 2.0, 1.0) * d))
    s = sigma * np.sqrt(v)
    step = s <= _STEP_RATIO * delta
    s = np.where(step, 1.0, s)
    p = (full & (estimate <= delta - _one_radius(d) * s)).astype(float)
    band = full & ~step & (p == 0.0) & (estimate < delta + _Z_ZERO * s)
    if band.any():
        sb = s[band]
        if d == 1:
            # ncx2 with one degree of freedom is |N(a_hat, s^2)| squared:
            # the same P in two normal CDFs.
            eb = estimate[band]
            value = special.ndtr((delta - eb) / sb) - special.ndtr(
                (-delta - eb) / sb)
        else:
            s2 = sb * sb
            with np.errstate(over="ignore", invalid="ignore"):
                value = special.chndtr(delta * delta / s2, d,
                                       est2[band] / s2)
        p[band] = np.clip(np.nan_to_num(value, nan=0.0), 0.0, 1.0)
    if step.any():
        p = np.where(step & full, (estimate <= delta).astype(float), p)
    return p, np.where(count > 0, estimate, np.nan)


def trend_layout(window: int, dim: int) -> dict[str, slice]:
    """The named slices of one trend window's flat state."""
    return packed_slices((
        ("buf_t", window), ("buf_x", window * dim), ("t_ref", 1), ("s_t", 1),
        ("s_tt", 1), ("sum_x", dim), ("s_tx", dim), ("s_xx", 1),
        ("count", 1), ("head", 1), ("since_resum", 1), ("rejected", 1),
        ("held", 1), ("last_distance", 1), ("probability", 1),
        ("estimate", 1)))[0]


def trend_params(params) -> TrendParams:
    """The TrendParams of a `confidence.ConfidenceParams` with model trend."""
    return TrendParams(window=int(params.trend_window or params.window),
                       dim=params.dim, delta=params.delta,
                       noise_std=params.noise_std,
                       outlier_gate=params.outlier_gate)


class TrendBank:
    """n independent windows of the last T valid time-stamped samples.

    `update(t, rel, valid, t_eval)` pushes one sample per window (skipping
    NaN or invalid rows) and refreshes `probability` and
    `estimated_distance` at t_eval (default: the sample time t).
    """

    def __init__(self, params: TrendParams, n: int = 1):
        if n < 1:
            fail("n (windows)", n, ">= 1")
        self.params = params
        self.n = int(n)
        self.reset()

    def reset(self) -> None:
        T, d, n = self.params.window, self.params.dim, self.n
        self.buf_t = np.zeros((n, T))
        self.buf_x = np.zeros((n, T, d))
        self.t_ref = np.zeros(n)
        self.s_t = np.zeros(n)
        self.s_tt = np.zeros(n)
        self.s_x = np.zeros((n, d))
        self.s_tx = np.zeros((n, d))
        self.s_xx = np.zeros(n)
        self.count = np.zeros(n, dtype=np.int64)
        self.head = np.zeros(n, dtype=np.int64)
        self.since_resum = np.zeros(n, dtype=np.int64)
        self.rejected = np.zeros(n, dtype=np.int64)
        self.probability = np.zeros(n)
        self.held = np.zeros(n)
        self.measured_distance = np.full(n, np.nan)
        self.estimated_distance = np.full(n, np.nan)
        self.variance_factor = np.full(n, np.nan)

    # Flat state (`trend_layout`): name -> attribute.
    _FIELDS = (("buf_t", "buf_t"), ("buf_x", "buf_x"), ("t_ref", "t_ref"),
               ("s_t", "s_t"), ("s_tt", "s_tt"), ("sum_x", "s_x"),
               ("s_tx", "s_tx"), ("s_xx", "s_xx"), ("count", "count"),
               ("head", "head"), ("since_resum", "since_resum"),
               ("rejected", "rejected"), ("held", "held"), ("last_distance", "measured_distance"),
               ("probability", "probability"),
               ("estimate", "estimated_distance"))

    def get_state(self, i: int = 0) -> np.ndarray:
        """Window i as a flat float vector (`trend_layout`)."""
        layout = trend_layout(self.params.window, self.params.dim)
        v = np.empty(layout["estimate"].stop)
        for name, attr in self._FIELDS:
            v[layout[name]] = np.ravel(getattr(self, attr)[i])
        return v

    def set_state(self, v, i: int = 0) -> None:
        """Load window i from a flat vector made by `get_state`."""
        layout = trend_layout(self.params.window, self.params.dim)
        v = np.asarray(v, dtype=float)
        if v.shape != (layout["estimate"].stop,):
            raise ValueError(f"state has shape {v.shape}; allowed: "
                             f"({layout['estimate'].stop},)")
        for name, attr in self._FIELDS:
            arr = getattr(self, attr)
            arr[i] = v[layout[name]].reshape(np.shape(arr[i]))

    @property
    def mean_vector(self) -> np.ndarray:
        """(n, d) window-mean relative vector (zeros for an empty window)."""
        return self.s_x / np.maximum(self.count, 1)[:, None]

    @property
    def full(self) -> np.ndarray:
        return self.count >= self.params.window

    def update(self, t, rel, valid=None, t_eval=None) -> None:
        d = self.params.dim
        rel = np.asarray(rel, dtype=float).reshape(self.n, d)
        t = np.broadcast_to(np.asarray(t, dtype=float), (self.n,))
        ok = np.all(np.isfinite(rel), axis=1) & np.isfinite(t)
        if valid is not None:
            ok &= np.asarray(valid, dtype=bool).reshape(self.n)
        if self.params.outlier_gate > 0 and ok.any():
            ok = self._gate(t, rel, ok)
        idx = np.nonzero(ok)[0]
        if idx.size == self.n:
            self._push_all(t, rel)
        elif idx.size:
            self._push(idx, t[idx], rel[idx])
        t_eval = t if t_eval is None else np.broadcast_to(
            np.asarray(t_eval, dtype=float), (self.n,))
        a_hat, v, rss = line_fit(self.count, self.s_t, self.s_tt, self.s_x,
                                 self.s_tx, self.s_xx, t_eval - self.t_ref)
        self.variance_factor = v
        fresh, self.estimated_distance = trend_probability(
            self.params, self.count, a_hat, v, rss)
        # Not full: P held at its last full-window value.
        self.held = np.where(self.full, fresh, self.held)
        self.probability = self.held

    def _gate(self, t, rel, ok) -> np.ndarray:
        """The prediction gate (only on full windows): the residual of each
        new sample from its window's line at the sample's time, against
        k sigma~ sqrt(1 + v) (an inlier's residual has variance
        sigma~^2 (1 + v): its own noise plus the fit's).  The window median
        of the other models would lag by half a window while moving; the
        line does not.  ceil(T / 2) rejections in a row: the world moved
        (or the line is wrong), the window restarts from this sample."""
        p = self.params
        T, d = p.window, p.dim
        check = np.nonzero(ok & (self.count >= T))[0]
        if not check.size:
            return ok
        a_hat, v, rss = line_fit(self.count[check], self.s_t[check],
                                 self.s_tt[check], self.s_x[check],
                                 self.s_tx[check], self.s_xx[check],
                                 t[check] - self.t_ref[check])
        if p.noise_std is not None:
            sigma = float(p.noise_std)
        else:
            sigma = np.sqrt(rss / ((T - 2.0) * d))
        radius = p.outlier_gate * np.maximum(sigma * np.sqrt(1.0 + v), 1e-12)
        resid = rel[check] - a_hat
        bad = np.sqrt(np.einsum("ij,ij->i", resid, resid)) > radius
        ok = ok.copy()
        ok[check[bad]] = False
        self.rejected[check[bad]] += 1
        self.rejected[check[~bad]] = 0
        restart = check[self.rejected[check] >= int(math.ceil(T / 2.0))]
        if restart.size:
            self._empty(restart)
            ok[restart] = True
        return ok

    def _empty(self, idx) -> None:
        """Empty windows idx (P stays held, measured_distance kept)."""
        for arr in (self.buf_t, self.buf_x, self.t_ref, self.s_t, self.s_tt,
                    self.s_x, self.s_tx, self.s_xx):
            arr[idx] = 0.0
        for arr in (self.count, self.head, self.since_resum, self.rejected):
            arr[idx] = 0

    def _push_all(self, t, x) -> None:
        """`_push` into every window at once: whole arrays, no index lists
        (the same arithmetic, so the same numbers)."""
        T = self.params.window
        self.measured_distance = np.sqrt(np.einsum("ij,ij->i", x, x))
        empty = self.count == 0
        if empty.any():
            self.t_ref = np.where(empty, t, self.t_ref)
        tau = t - self.t_ref
        h = self.head
        # Windows pushed in step share one head: a slice, not a gather.
        if (h == h[0]).all():
            at_t, at_x = (slice(None), int(h[0])), (slice(None), int(h[0]))
        else:
            rows = np.arange(self.n)
            at_t, at_x = (rows, h), (rows, h)
        full = self.count >= T
        old_tau = np.where(full, self.buf_t[at_t] - self.t_ref, 0.0)
        old_x = np.where(full[:, None], self.buf_x[at_x], 0.0)
        self.buf_t[at_t] = t
        self.buf_x[at_x] = x
        self.s_t += tau - old_tau
        self.s_tt += tau * tau - old_tau * old_tau
        self.s_x += x - old_x
        self.s_tx += tau[:, None] * x - old_tau[:, None] * old_x
        self.s_xx += (np.einsum("ij,ij->i", x, x)
                      - np.einsum("ij,ij->i", old_x, old_x))
        self.head = (h + 1) % T
        self.count = np.minimum(self.count + 1, T)
        self.since_resum += 1
        due = np.nonzero(self.since_resum >= T)[0]
        if due.size:
            self._resum(due, t[due])

    def _push(self, idx, t, x) -> None:
        T = self.params.window
        self.measured_distance[idx] = np.linalg.norm(x, axis=1)
        empty = self.count[idx] == 0
        self.t_ref[idx[empty]] = t[empty]
        tau = t - self.t_ref[idx]
        h = self.head[idx]
        full = self.count[idx] >= T
        old_tau = np.where(full, self.buf_t[idx, h] - self.t_ref[idx], 0.0)
        old_x = np.where(full[:, None], self.buf_x[idx, h], 0.0)
        self.buf_t[idx, h] = t
        self.buf_x[idx, h] = x
        self.s_t[idx] += tau - old_tau
        self.s_tt[idx] += tau * tau - old_tau * old_tau
        self.s_x[idx] += x - old_x
        self.s_tx[idx] += tau[:, None] * x - old_tau[:, None] * old_x
        self.s_xx[idx] += (np.einsum("ij,ij->i", x, x)
                           - np.einsum("ij,ij->i", old_x, old_x))
        self.head[idx] = (h + 1) % T
        self.count[idx] = np.minimum(self.count[idx] + 1, T)
        self.since_resum[idx] += 1
        due = idx[self.since_resum[idx] >= T]
        if due.size:
            self._resum(due, t[self.since_resum[idx] >= T])

    def _resum(self, idx, t_new) -> None:
        """Exact sums from the buffer about a new reference time (the newest
        sample), so that the running sums neither drift nor lose precision."""
        T = self.params.window
        rows = np.arange(T)[None, :] < self.count[idx][:, None]
        self.t_ref[idx] = t_new
        tau = np.where(rows, self.buf_t[idx] - t_new[:, None], 0.0)
        x = self.buf_x[idx] * rows[:, :, None]
        self.s_t[idx] = tau.sum(axis=1)
        self.s_tt[idx] = (tau * tau).sum(axis=1)
        self.s_x[idx] = x.sum(axis=1)
        self.s_tx[idx] = np.einsum("kt,ktd->kd", tau, x)
        self.s_xx[idx] = np.einsum("ktd,ktd->k", x, x)
        self.since_resum[idx] = 0


def endpoint_variance_factor(window: int) -> float:
    """v for T equally spaced samples evaluated at the newest one:
    2(2T - 1) / (T (T + 1))."""
    T = int(window)
    return 2.0 * (2 * T - 1) / (T * (T + 1))


class ScalarTrendWindow:
    """One trend window behind `windows.ScalarWindow`'s interface (what the
    Drake `ConfidenceEstimator` calls): a `TrendBank` with n = 1."""

    def __init__(self, params):
        self.params = params
        self._bank = TrendBank(trend_params(params), 1)

    def state_size(self) -> int:
        tp = self._bank.params
        return trend_layout(tp.window, tp.dim)["estimate"].stop

    def get_state(self) -> np.ndarray:
        return self._bank.get_state(0)

    def state_list(self) -> list:
        """`get_state` as a list of floats."""
        return self._bank.get_state(0).tolist()

    def set_state(self, v) -> None:
        self._bank.set_state(np.asarray(v, dtype=float), 0)

    def update(self, rel, valid: bool = True, t: float = 0.0) -> None:
        """Push one sample (d,) taken at time t; skipped when invalid."""
        self._bank.update(t, np.reshape(np.asarray(rel, dtype=float),
                                        (1, -1)), [bool(valid)])

    def update_floats(self, x: list, ok: bool, t: float = 0.0) -> None:
        """`update` of a list of d floats (`windows.ScalarWindow`'s)."""
        self.update(x, ok, t)

    @property
    def probability(self) -> float:
        return float(self._bank.probability[0])

    @property
    def estimated_distance(self) -> float:
        return float(self._bank.estimated_distance[0])

    @property
    def measured_distance(self) -> float:
        return float(self._bank.measured_distance[0])

    @property
    def mean_vector(self) -> np.ndarray:
        return self._bank.mean_vector[0]

    @property
    def full(self) -> bool:
        return bool(self._bank.full[0])

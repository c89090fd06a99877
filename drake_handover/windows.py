"""The sliding windows of eq. (8): the last T_k valid relative vectors and
their running sums, from which `confidence.probability_from_sums` gives P.

* `WindowBank`: n independent windows vectorised over numpy arrays (the
  Monte Carlo, n = seeds).
* `ScalarWindow`: one window in plain Python floats (what the Drake
  `ConfidenceEstimator` runs at every sample), the same semantics.
* `state_layout`: the named slices of one window's flat state, shared by
  both (their `get_state` / `set_state` are interchangeable).

The window holds the last T_k *valid* samples: a NaN or invalid sample is
skipped, never zero-filled.  Dropouts are no evidence either way: a window
that is not full reports P held at its last full-window value (`held`; 0
before the first); with ``max_gap`` > 0 a window that has seen no valid
sample for ``max_gap`` updates is emptied (stale) and refills, P held; with
``drift_var`` > 0 it is kept and its P decays by the staleness law
(`confidence.inflated_variance`, `gap` = updates since the newest accepted
sample).  The optional median gate, its restart after ceil(T_k / 2)
rejections in a row (from those rejected samples, the "streak") and the
O(1) running sums (re-summed from the buffer every T_k pushes) are
described in `drake_handover.confidence`.

Layer: numerics (numpy/scipy; no Drake).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from drake_handover.confidence import (_STEP_RATIO, _Z_ZERO,
                                       ConfidenceParams, _one_radius,
                                       chi_mean, inflated_variance,
                                       probability_from_sums)
from drake_handover.errors import fail


def state_layout(params: ConfidenceParams) -> dict[str, slice]:
    """The named slices of one window's flat state (the ConfidenceEstimator's
    discrete state): buf (T_k * d, the ring), streak ((ceil(T_k / 2) - 1)
    * d, the gate's rejected samples in a row), sum_x (d), sum_x2, sum_r,
    sum_r2, count, head, since_resum, rejected, gap (updates since the last
    valid sample), held (the last full-window P), last_distance (the
    measured distance), probability, estimate."""
    T, d = params.window, params.dim
    layout, offset = {}, 0
    for name, size in (("buf", T * d), ("streak", (_streak(T) - 1) * d),
                       ("sum_x", d), ("sum_x2", 1),
                       ("sum_r", 1), ("sum_r2", 1), ("count", 1),
                       ("head", 1), ("since_resum", 1), ("rejected", 1),
                       ("gap", 1), ("held", 1), ("last_distance", 1), ("probability", 1),
                       ("estimate", 1)):
        layout[name] = slice(offset, offset + size)
        offset += size
    return layout


def _streak(window: int) -> int:
    """ceil(T_k / 2): the median gate's rejections in a row that restart a
    window (from those rejected samples: the evidence that the world
    moved)."""
    return int(math.ceil(window / 2.0))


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
        self._gate_streak = _streak(T)
        self._rows = np.arange(self.n)
        self.reset()

    # -- state -------------------------------------------------------------
    def reset(self) -> None:
        T, d, n = self.params.window, self.params.dim, self.n
        self.buf = np.zeros((n, T, d))
        self.streak = np.zeros((n, _streak(T) - 1, d))
        self.sum_x = np.zeros((n, d))
        self.sum_x2 = np.zeros(n)
        self.sum_r = np.zeros(n)
        self.sum_r2 = np.zeros(n)
        self.count = np.zeros(n, dtype=np.int64)
        self.head = np.zeros(n, dtype=np.int64)
        self.since_resum = np.zeros(n, dtype=np.int64)
        self.rejected = np.zeros(n, dtype=np.int64)
        self.gap = np.zeros(n, dtype=np.int64)
        self.held = np.zeros(n)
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
        v[L["streak"]] = self.streak[i].ravel()
        v[L["sum_x"]] = self.sum_x[i]
        v[L["sum_x2"]] = self.sum_x2[i]
        v[L["sum_r"]] = self.sum_r[i]
        v[L["sum_r2"]] = self.sum_r2[i]
        v[L["count"]] = self.count[i]
        v[L["head"]] = self.head[i]
        v[L["since_resum"]] = self.since_resum[i]
        v[L["rejected"]] = self.rejected[i]
        v[L["gap"]] = self.gap[i]
        v[L["held"]] = self.held[i]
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
        self.streak[i] = v[L["streak"]].reshape(-1, d)
        self.sum_x[i] = v[L["sum_x"]]
        self.sum_x2[i] = v[L["sum_x2"]][0]
        self.sum_r[i] = v[L["sum_r"]][0]
        self.sum_r2[i] = v[L["sum_r2"]][0]
        self.count[i] = int(v[L["count"]][0])
        self.head[i] = int(v[L["head"]][0])
        self.since_resum[i] = int(v[L["since_resum"]][0])
        self.rejected[i] = int(v[L["rejected"]][0])
        self.gap[i] = int(v[L["gap"]][0])
        self.held[i] = v[L["held"]][0]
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
        if p.max_gap > 0:
            stale = np.nonzero((np.where(ok, 0, self.gap + 1) >= p.max_gap)
                               & (self.count > 0))[0]
            if stale.size:
                self._empty(stale)
        if p.outlier_gate > 0 and ok.any():
            ok = self._gate(rel, ok)
        if p.max_gap > 0 or p.drift_var > 0:
            # Updates since the newest sample that entered the window (a
            # sample the gate rejects is no evidence of the window's).
            self.gap = np.where(ok, 0, self.gap + 1)
        idx = np.nonzero(ok)[0]
        if idx.size == self.n:
            self._push_all(rel)
        elif idx.size:
            self._push(idx, rel[idx])
        if not self.with_probability:
            return
        fresh, self.estimated_distance = probability_from_sums(
            p, self.count, self.sum_x, self.sum_x2, self.sum_r, self.sum_r2,
            self.gap)
        # Not full: P held at its last full-window value.
        self.held = np.where(self.count >= p.window, fresh, self.held)
        self.probability = self.held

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
        S = self._gate_streak
        keep = check[bad & (self.rejected[check] < S)]
        if keep.size:
            self.streak[keep, self.rejected[keep] - 1] = rel[keep]
        restart = check[self.rejected[check] >= S]
        if restart.size:
            # The world moved: a new window from the rejected streak on
            # (this sample is pushed by the caller).
            streak = self.streak[restart].copy()
            self._empty(restart)
            for j in range(S - 1):
                self._push(restart, streak[:, j])
            ok[restart] = True
        return ok

    def _empty(self, idx) -> None:
        """Empty windows idx (P stays held, measured_distance kept)."""
        self.count[idx] = 0
        self.head[idx] = 0
        self.buf[idx] = 0.0
        self.sum_x[idx] = 0.0
        self.sum_x2[idx] = 0.0
        self.sum_r[idx] = 0.0
        self.sum_r2[idx] = 0.0
        self.since_resum[idx] = 0
        self.rejected[idx] = 0
        self.streak[idx] = 0.0


def make_window(params: ConfidenceParams):
    """The scalar window of `params.model`: ScalarWindow, or the trend
    model's `trend.ScalarTrendWindow`; (window, its state layout)."""
    if params.model == "trend":
        from drake_handover.trend import (ScalarTrendWindow, trend_layout,
                                          trend_params)
        tp = trend_params(params)
        return ScalarTrendWindow(params), trend_layout(tp.window, tp.dim)
    return ScalarWindow(params), state_layout(params)


def make_bank(params: ConfidenceParams, n: int, with_probability=True):
    """n windows of `params.model` (WindowBank or trend.TrendBank); both
    take `update(rel, valid)`, the trend bank also the sample time t."""
    if params.model == "trend":
        from drake_handover.trend import TrendBank, trend_params
        return TrendBank(trend_params(params), n)
    return WindowBank(params, n, with_probability=with_probability)


def _ndtr(x: float) -> float:
    """Phi(x) in plain floats (scipy's ndtr is erfc-based the same way)."""
    return 0.5 * math.erfc(-x * _SQRT1_2)


_SQRT1_2 = math.sqrt(0.5)


def _probability_scalar(params: ConfidenceParams, count: int, sum_x,
                        sum_x2: float, sum_r: float,
                        gap: int = 0) -> tuple[float, float]:
    """`probability_from_sums` for one window, in plain Python floats (the
    scalar path: the same formulas without numpy's per-call overhead)."""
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
        # P(-delta <= Delta <= delta_in) (`confidence._interval`).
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
            p = (_ndtr((params.delta_in - m) / s)
                 - _ndtr((-delta - m) / s))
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
                p = 0.0      # the band's bound (confidence._Z_ZERO)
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


class ScalarWindow:
    """One window (the scalar path), in plain Python floats.

    The same semantics as `WindowBank(params, n=1)` and the same flat state
    layout (`get_state` / `set_state` are interchangeable), at a fraction of
    numpy's per-call overhead: this is what the Drake `ConfidenceEstimator`
    runs at every sensor sample.  The ring (`buf`, T_k * d) and the gate's
    streak are flat lists in that layout (row k of the ring is
    buf[k d:(k + 1) d]), so that `state_list` is a concatenation.
    """

    def __init__(self, params: ConfidenceParams,
                 with_probability: bool = True):
        self.params = params
        # False: `update` keeps the window (its mean) and the measured
        # distance only, as `WindowBank`'s flag.
        self.with_probability = bool(with_probability)
        self._size = state_layout(params)["estimate"].stop
        self._gate_streak = _streak(params.window)
        self._T, self._d = params.window, params.dim
        # The updates since the newest accepted sample are counted.
        self._track_gap = params.max_gap > 0 or params.drift_var > 0
        self.reset()

    def reset(self) -> None:
        T, d = self._T, self._d
        self.buf = [0.0] * (T * d)
        self.streak = [0.0] * ((self._gate_streak - 1) * d)
        self.sum_x = [0.0] * d
        self.sum_x2 = 0.0
        self.sum_r = 0.0
        self.count = 0
        self.head = 0
        self.since_resum = 0
        self.rejected = 0
        self.gap = 0
        self.held = 0.0
        self.measured_distance = math.nan
        self.probability = 0.0
        self.estimated_distance = math.nan

    def state_size(self) -> int:
        return self._size

    def state_list(self) -> list:
        """The flat state as a list of floats, in `WindowBank`'s layout."""
        return (self.buf + self.streak + self.sum_x
                + [self.sum_x2, self.sum_r, self.sum_x2, float(self.count),
                   float(self.head), float(self.since_resum),
                   float(self.rejected), float(self.gap), self.held,
                   self.measured_distance,
                   self.probability, self.estimated_distance])

    def get_state(self) -> np.ndarray:
        """The flat state, in `WindowBank`'s layout."""
        return np.array(self.state_list())

    def set_state(self, v) -> None:
        """Load a flat state made by `get_state` (or `WindowBank`): an
        array or a list of floats."""
        v = v.tolist() if isinstance(v, np.ndarray) else list(v)
        if len(v) != self._size:
            raise ValueError(f"state has {len(v)} entries; allowed: "
                             f"{self._size}")
        d = self._d
        o = self._T * d
        self.buf = v[:o]
        s = o + (self._gate_streak - 1) * d
        self.streak = v[o:s]
        self.sum_x = v[s:s + d]
        (self.sum_x2, self.sum_r, _, count, head, since, rejected, gap,
         self.held, self.measured_distance, self.probability,
         self.estimated_distance) = v[s + d:]
        self.count, self.head = int(count), int(head)
        self.since_resum, self.rejected = int(since), int(rejected)
        self.gap = int(gap)

    @property
    def full(self) -> bool:
        return self.count >= self._T

    @property
    def mean_vector(self) -> np.ndarray:
        return np.asarray(self.sum_x) / max(self.count, 1)

    def update(self, rel, valid: bool = True, t: float = 0.0) -> None:
        """Push one sample (d,); skipped when invalid or not finite (t, the
        sample time, is for the trend model's interface only)."""
        if isinstance(rel, np.ndarray):
            x = rel.ravel().tolist()
        elif isinstance(rel, list) and all(type(v) is float for v in rel):
            x = rel
        else:
            x = [float(v) for v in np.ravel(rel)]
        if len(x) != self._d:
            raise ValueError(f"rel has {len(x)} entries; allowed: "
                             f"{self._d}")
        self.update_floats(x, bool(valid))

    def update_floats(self, x: list, ok: bool, t: float = 0.0) -> None:
        """`update` of a list of d Python floats (not kept: copied into
        the ring), `ok` the validity (t as in `update`)."""
        if ok:
            for v in x:
                if not math.isfinite(v):
                    ok = False
                    break
        p = self.params
        max_gap = p.max_gap
        if max_gap > 0 and not ok and self.gap + 1 >= max_gap \
                and self.count > 0:
            self.reset_window()
        if ok and p.outlier_gate > 0:
            ok = self._gate(x)
        if self._track_gap:
            # Updates since the newest sample that entered the window.
            self.gap = 0 if ok else self.gap + 1
        if ok:
            self._push(x)
        if not self.with_probability:
            return
        fresh, self.estimated_distance = _probability_scalar(
            p, self.count, self.sum_x, self.sum_x2, self.sum_r, self.gap)
        if self.count >= self._T:
            self.held = fresh
        self.probability = self.held

    def _push(self, x) -> None:
        T, d = self._T, self._d
        buf = self.buf
        o = self.head * d
        if d == 1:
            # The same arithmetic as below, without the loops (0 + v v is
            # v v exactly).
            v = x[0]
            r2 = v * v
            r = math.sqrt(r2)
            if self.count >= T:
                old = buf[o]
                o2 = old * old
                self.sum_x = [self.sum_x[0] + v - old]
                self.sum_x2 += r2 - o2
                self.sum_r += r - math.sqrt(o2)
            else:
                self.sum_x = [self.sum_x[0] + v]
                self.sum_x2 += r2
                self.sum_r += r
                self.count += 1
            buf[o] = v
        else:
            r2 = 0
            for v in x:
                r2 += v * v
            r = math.sqrt(r2)
            if self.count >= T:
                old = buf[o:o + d]
                o2 = 0
                for v in old:
                    o2 += v * v
                self.sum_x = [s + a - b
                              for s, a, b in zip(self.sum_x, x, old)]
                self.sum_x2 += r2 - o2
                self.sum_r += r - math.sqrt(o2)
            else:
                self.sum_x = [s + a for s, a in zip(self.sum_x, x)]
                self.sum_x2 += r2
                self.sum_r += r
                self.count += 1
            buf[o:o + d] = x
        self.measured_distance = r
        self.head = (self.head + 1) % T
        self.since_resum += 1
        if self.since_resum >= T:
            self._resum()

    def _resum(self) -> None:
        """Exact sums from the ring (keeps the running sums from
        drifting), in the order of `WindowBank._resum`."""
        d, buf = self._d, self.buf
        n = self.count * d
        self.sum_x = [sum(buf[j:n:d]) for j in range(d)]
        norms2 = ([v * v for v in buf[:n]] if d == 1 else
                  [sum(v * v for v in buf[k:k + d]) for k in range(0, n, d)])
        self.sum_x2 = sum(norms2)
        self.sum_r = sum(math.sqrt(v) for v in norms2)
        self.since_resum = 0

    def _gate(self, x) -> bool:
        p = self.params
        T, d = self._T, self._d
        if self.count < T:
            return True
        if p.noise_std is not None:
            sigma = float(p.noise_std)
        else:
            m2 = sum(s * s for s in self.sum_x) / (T * T)
            sigma = math.sqrt(max(self.sum_x2 - T * m2, 0.0) / ((T - 1) * d))
        # |x - the component-wise median| (np.median's value: the middle
        # one, or the mean of the two middle ones), in plain floats.
        mid, odd = T // 2, T % 2
        dist2 = 0.0
        buf = self.buf
        for j in range(d):
            col = sorted(buf[j::d] if d > 1 else buf)
            med = col[mid] if odd else (col[mid - 1] + col[mid]) / 2.0
            dist2 += (x[j] - med) ** 2
        dist = math.sqrt(dist2)
        if dist <= p.outlier_gate * max(sigma, 1e-12):
            self.rejected = 0
            return True
        self.rejected += 1
        if self.rejected < self._gate_streak:
            o = (self.rejected - 1) * d
            self.streak[o:o + d] = x
            return False
        # The world moved: a new window from the rejected streak on (x is
        # pushed by the caller).
        streak = self.streak
        self.reset_window()
        for o in range(0, len(streak), d):
            self._push(streak[o:o + d])
        return True

    def reset_window(self) -> None:
        """Empty the window (keeps the last measured distance, the held P
        and the gap count)."""
        last, held, gap = self.measured_distance, self.held, self.gap
        self.reset()
        self.measured_distance, self.held, self.gap = last, held, gap
        self.probability = held

"""`WindowBank`: n independent windows of eq. (8) vectorised over numpy
arrays (the Monte Carlo, n = seeds); the semantics are the package's
(`drake_handover.confidence.windows`).

Layer: numerics.
"""

from __future__ import annotations

import numpy as np

from drake_handover.confidence.probability import ConfidenceParams, probability_from_sums
from drake_handover.errors import fail
from drake_handover.confidence.windows.layout import _streak, state_layout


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
        fresh, self.estimated_distance = self._probabilities()
        # Not full: P held at its last full-window value.
        self.held = np.where(self.count >= p.window, fresh, self.held)
        self.probability = self.held

    def _probabilities(self) -> tuple[np.ndarray, np.ndarray]:
        """(P (n,), estimate (n,)) of every window, by the one formula
        `probability_from_sums`, window by window."""
        p = self.params
        out = [probability_from_sums(p, c, sx, s2, sr, g)
               for c, sx, s2, sr, g in zip(
                   self.count.tolist(), self.sum_x.tolist(),
                   self.sum_x2.tolist(), self.sum_r.tolist(),
                   self.gap.tolist())]
        prob, estimate = np.array(out).T
        return prob, estimate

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

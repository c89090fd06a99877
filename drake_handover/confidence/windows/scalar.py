"""`ScalarWindow`: one window of eq. (8) in plain Python floats; P from
`confidence.probability.probability_from_sums`; the semantics and the
state layout are `bank.WindowBank`'s (`drake_handover.confidence.windows`).

Layer: numerics.
"""

from __future__ import annotations

import math

import numpy as np

from drake_handover.confidence.probability import (ConfidenceParams,
                                                   probability_from_sums)
from drake_handover.confidence.windows.layout import _streak, state_layout


class ScalarWindow:
    """One window (the scalar path), in plain Python floats.

    The same semantics as `WindowBank(params, n=1)` and the same flat state
    layout (`get_state` / `set_state` are interchangeable), in plain floats:
    what the Drake `ConfidenceEstimator` runs at every sensor sample.  The ring (`buf`, T_k * d) and the gate's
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
        # The gate's radius k sigma~ when sigma~ is known (else per sample).
        self._gate_radius = (
            params.outlier_gate * max(float(params.noise_std), 1e-12)
            if params.noise_std is not None else None)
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
        flat = self.state_list()
        return np.fromiter(flat, float, len(flat))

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
        fresh, self.estimated_distance = probability_from_sums(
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
        T, d = self._T, self._d
        if self.count < T:
            return True
        radius = self._gate_radius
        if radius is None:
            m2 = sum(s * s for s in self.sum_x) / (T * T)
            sigma = math.sqrt(max(self.sum_x2 - T * m2, 0.0) / ((T - 1) * d))
            radius = self.params.outlier_gate * max(sigma, 1e-12)
        # |x - the component-wise median| (np.median's value: the middle
        # one, or the mean of the two middle ones), in plain floats.
        mid, odd = T // 2, T % 2
        buf = self.buf
        if d == 1:
            col = sorted(buf)
            med = col[mid] if odd else (col[mid - 1] + col[mid]) / 2.0
            dist = math.sqrt((x[0] - med) ** 2)
        else:
            dist2 = 0.0
            for j in range(d):
                col = sorted(buf[j::d])
                med = col[mid] if odd else (col[mid - 1] + col[mid]) / 2.0
                dist2 += (x[j] - med) ** 2
            dist = math.sqrt(dist2)
        if dist <= radius:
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

"""The mocap's object filter for the virtual-object planner: numpy only.

`ObjectFilter`: a constant-acceleration Kalman filter of one 3-D point
(state rows p (m), v (m/s), a (m/s^2); columns x, y, z; one 3 x 3
covariance shared by the axes), giving x^e, xd^e and xdd^e of eq. (14)
from noisy mocap samples (sigma `noise_std`, m) that may drop out or be
wrong (Fig. 5).  Process noise: white jerk of std `jerk_std` (m/s^3).

Dropouts: between samples the filter predicts; the predicted acceleration
decays with time constant `accel_decay_s` and, 50 ms after the last valid
sample, the velocity with `velocity_decay_s`; once `hold_s` (s) have passed
without a valid sample the filter HOLDS: velocity and acceleration are zero
and the position stays where it was predicted then (the covariance keeps
growing, so the first sample after the dropout is weighed as new).  A
dropout of length T therefore moves the estimate by at most about
|v| min(T, hold_s).  Wrong samples: with `gate` > 0 a sample farther than
`gate` sigmas (3-D: |innovation|^2 > gate^2 * 3 S) from the prediction is
rejected, unless `max_rejections` in a row say the object really moved
(then the filter re-starts there).
"""

from __future__ import annotations

import math

import numpy as np


class ObjectFilter:
    """Constant-acceleration Kalman filter of a 3-D point, for the mocap.

    Gives x^e, xd^e, xdd^e (needed by the gamma terms of (14)) from noisy
    samples that may drop out or be wrong (the module doc: the decay and
    hold through dropouts, the gate).  The three axes share one covariance
    (they see the same samples).
    """

    def __init__(self, noise_std: float, jerk_std: float = 50.0,
                 accel_decay_s: float = 0.3, velocity_decay_s: float = 1.0,
                 gate: float = 0.0, max_rejections: int = 10,
                 hold_s: float = math.inf):
        self.r = max(noise_std, 1e-6) ** 2
        self.q = jerk_std ** 2
        self.accel_decay = accel_decay_s
        self.velocity_decay = velocity_decay_s
        self.gate = gate
        self.max_rejections = max_rejections
        self.hold_s = hold_s
        self._cache = {}
        self.reset()

    def reset(self, position=None):
        self.s = np.zeros((3, 3))         # rows p, v, a; columns x, y, z
        self.P = np.diag([1.0, 1.0, 1.0])
        self.initialised = False
        self.since_sample = 0.0
        self.rejections = 0
        if position is not None:
            self.s[0] = position
            self.P = np.diag([self.r, 1.0, 10.0])
            self.initialised = True

    def predict(self, dt: float) -> None:
        if not self.initialised:
            return
        self.since_sample += dt
        F, FT, QG = self._transition(dt, self.since_sample > 0.05)
        self.s = F @ self.s
        self.P = F @ self.P @ FT + QG
        if self.since_sample >= self.hold_s - 1e-12:
            self.s[1:] = 0.0

    def _transition(self, dt: float, decaying: bool):
        """(F, F^T, q G G^T) for a step dt, cached (dt is the same each
        control step, so this is built twice per run, not every step)."""
        key = (dt, decaying)
        hit = self._cache.get(key)
        if hit is None:
            fa = math.exp(-dt / self.accel_decay)
            fv = math.exp(-dt / self.velocity_decay) if decaying else 1.0
            F = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, fv, dt],
                          [0.0, 0.0, fa]])
            G = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
            hit = (F, F.T.copy(), self.q * np.outer(G, G))
            self._cache[key] = hit
        return hit

    def update(self, z) -> bool:
        """Fuse one sample (3,); NaN is skipped.  Returns True if used."""
        z = np.asarray(z, float)
        if not np.isfinite(z).all():
            return False
        if not self.initialised:
            self.reset(z)
            self.since_sample = 0.0
            return True
        innov = z - self.s[0]
        S = self.P[0, 0] + self.r
        if self.gate > 0 and float(innov @ innov) > self.gate**2 * S * 3:
            self.rejections += 1
            if self.rejections < self.max_rejections:
                return False
            self.reset(z)
            return True
        self.rejections = 0
        K = self.P[:, 0] / S
        # np.outer as broadcasting (the same products; no Python frames:
        # this runs on every mocap sample).
        self.s = self.s + K[:, None] * innov[None, :]
        self.P = self.P - K[:, None] * self.P[0, None, :]
        self.since_sample = 0.0
        return True

    @property
    def position(self):
        return self.s[0].copy()

    @property
    def velocity(self):
        return self.s[1].copy()

    @property
    def acceleration(self):
        return self.s[2].copy()

"""Force-sensorless evidence that the person carries the box: numerics only.

The robots have no force sensor.  Two estimates of the vertical load the
pads carry, and one probability (eq. (8) with a one-sided distance):

1. **Momentum observer** (De Luca & Mattone, 2005), on the arms' model, the
   commanded torque tau and the encoders (q, v).  With p = M(q) v,
   p_dot = tau - D v + C(q, v)^T v - g(q) + tau_ext, the residual

       r(t) = K (p(t) - p(0) - int_0^t (tau - D v + C^T v - g + r) ds)   (1)

   obeys r_dot = K (tau_ext - r): a first-order low-pass of the external
   joint torque with bandwidth K (1/s), needing no acceleration.  Drake's
   bias term gives C v; C^T v = M_dot v - C v, with M_dot v from a finite
   difference of M along v (`coriolis_transpose_term`).  g here is the
   gravity torque (-tau_g of Drake's sign convention), D the joint damping.
   The external torque comes from the box on the pads:
   tau_ext = -blkdiag(J_1, J_2)^T F, with F (12) the pads' wrenches ON the
   box, [m, f] per pad in the world; the least-squares F and the pads'
   vertical support S = f_1,z + f_2,z are `pad_support` (12 unknowns, 14
   equations: least squares with a small ridge).

   Why not the contact controller's own prediction J_c^T lambda = (I - P)
   (M qdd + h - tau)?  It is computed from the commanded qdd of eq. (23)
   under the MODELLED load: it says what the controller intends the pads to
   do, and it does not change when a person lifts the box until the
   controller's impedance reacts.  The observer measures what the arms
   actually feel (tau and the encoders' motion), so the person's lift
   appears in it directly.

2. **Mocap** (the box rising): while u1 holds the box, the object
   impedance of eq. (26) pushes it down with K_z e when it rises by e
   above where the robots hold it, on top of the modelled weight W; so
   quasi-statically the robots' share is s_m = 1 - K_z (e_m - e_ref) / W,
   with e_m = z_m - z_d the mocap's box height (mean of the two grab
   points) above the controller's desired height.  e_ref is e_m while the
   robots carry the box alone: a running mean of e_m over the samples where
   the observer says s_obs >= 0.9 (at most the last `max_count`;
   `update_reference`), which absorbs the box's sag in the grasp; s_m is
   NaN until it has a few samples.

The fused share is the inverse-variance mean of s_obs = S / W and s_m
(`fuse_shares`), with the calibrated per-sample noise of each.

**The release probability** (eq. (8), Section V's "other monotonic distance
functions"): the distance is the robots' share s itself and the threshold
the fraction f.  Over a window of T_k valid samples of the fused share,
with a flat prior and the calibrated std sigma_w of the window mean,
s | data ~ N(mean, sigma_w^2) and

    P(s <= f) = Phi((f - mean) / sigma_w)                             (2)

(`share_probability`); 0 until the window is full.  sigma_w is calibrated
on logged runs as the std of the window-mean error (the samples of (1) are
correlated over 1/K, so sigma / sqrt(T_k) would be overconfident).

Layer: numerics (numpy, scipy).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import special
from scipy.linalg import lapack as _lapack


@functools.lru_cache(maxsize=8)
def _ridge_eye(k: int, ridge: float) -> np.ndarray:
    """ridge I (k x k), read-only, made once per (k, ridge)."""
    out = ridge * np.eye(k)
    out.setflags(write=False)
    return out


def observer_step(r: np.ndarray, integral: np.ndarray, p: np.ndarray,
                  p0: np.ndarray, tau: np.ndarray, damping_torque: np.ndarray,
                  coriolis_t: np.ndarray, gravity: np.ndarray, gain: float,
                  h: float):
    """One explicit step of the observer (1) over a period h.

    Args (n,) each: r, integral: the residual and the integral of (1) at the
    previous sample; p = M v now; p0 = M v at the start; tau: the torque
    applied over the last period; damping_torque = D v; coriolis_t =
    C^T v; gravity = g(q) (the torque gravity exerts is -g).  Returns
    (r_new, integral_new)."""
    integral = integral + h * (tau - damping_torque + coriolis_t - gravity
                               + r)
    return gain * (p - p0 - integral), integral


def coriolis_transpose_term(M: np.ndarray, M_ahead: np.ndarray,
                            eps: float, v: np.ndarray,
                            bias: np.ndarray) -> np.ndarray:
    """C(q, v)^T v = M_dot v - C v, with M_dot ~ (M(q + eps v) - M(q)) / eps
    and bias = C(q, v) v (Drake's CalcBiasTerm)."""
    return (M_ahead - M).dot(v) / eps - bias


def pad_wrenches(J_blk: np.ndarray, r: np.ndarray,
                 ridge: float = 1e-6) -> np.ndarray:
    """The pads' wrenches on the box F (12, [m, f] per pad, world) that
    explain the external torque r = -J_blk^T F in least squares (ridge
    regularised: the 14 x 12 J_blk^T may be near rank deficient)."""
    # LAPACK gesv directly (numpy.linalg.solve's algorithm), on its own
    # temporaries (overwritten, not copied).
    _, _, F, info = _lapack.dgesv(J_blk.dot(J_blk.T)
                                  + _ridge_eye(J_blk.shape[0], ridge),
                                  J_blk.dot(r), overwrite_a=1, overwrite_b=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"singular matrix (gesv info {info})")
    return -F


def pad_support(J_blk: np.ndarray, r: np.ndarray) -> float:
    """S: the vertical force the two pads exert on the box, N (along +z,
    the world's up)."""
    F = pad_wrenches(J_blk, r)
    return float(F[5] + F[11])


def update_reference(z_ref: float, count: int, z_box: float, s_obs: float,
                     carry_share: float = 0.9, max_count: int = 200):
    """(e_ref, count) after one mocap sample e_m = z_box (module doc, item
    2; heights relative to the desired one):
    a running mean while s_obs >= carry_share, else unchanged."""
    if not (math.isfinite(z_box) and s_obs >= carry_share):
        return z_ref, count
    count = min(count + 1, max_count)
    return z_ref + (z_box - z_ref) / count, count


def mocap_share(z_box: float, z_ref: float, stiffness_z: float,
                weight: float) -> float:
    """s_m = 1 - K_z (z_m - z_ref) / W (module doc, item 2)."""
    return 1.0 - stiffness_z * (z_box - z_ref) / weight


def fuse_shares(s_obs: float, sigma_obs: float, s_mocap: float,
                sigma_mocap: float) -> float:
    """The inverse-variance mean of the two shares; a NaN (no mocap sample)
    or an infinite sigma drops that estimate."""
    if not math.isfinite(s_mocap) or not math.isfinite(sigma_mocap):
        return float(s_obs)
    w_o, w_m = 1.0 / sigma_obs ** 2, 1.0 / sigma_mocap ** 2
    return float((w_o * s_obs + w_m * s_mocap) / (w_o + w_m))


def fused_sigma(sigma_obs: float, sigma_mocap: float) -> float:
    """The per-sample std of the fused share."""
    if not math.isfinite(sigma_mocap):
        return float(sigma_obs)
    return float(1.0 / math.sqrt(sigma_obs ** -2 + sigma_mocap ** -2))


def share_probability(mean, full, fraction: float, sigma_w: float):
    """P(s <= fraction) of (2), vectorised: Phi((f - mean) / sigma_w) where
    the window is full, else 0.  sigma_w = 0 gives the step 1[mean <= f]."""
    mean = np.asarray(mean, dtype=float)
    full = np.asarray(full, dtype=bool)
    if sigma_w <= 0.0:
        p = (mean <= fraction).astype(float)
    else:
        p = special.ndtr((fraction - mean) / sigma_w)
    return np.where(full & np.isfinite(mean), p, 0.0)


def window_mean_sigma(errors: np.ndarray, window: int) -> float:
    """The calibration of sigma_w: the std of the T_k-sample running mean of
    logged estimate errors (estimate - truth, one run's samples in order)."""
    e = np.asarray(errors, dtype=float)
    e = e[np.isfinite(e)]
    if len(e) < window:
        return float("nan")
    c = np.cumsum(np.concatenate([[0.0], e]))
    means = (c[window:] - c[:-window]) / window
    return float(np.sqrt(np.mean(means ** 2)))

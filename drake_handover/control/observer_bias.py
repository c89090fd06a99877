"""The momentum observer's bias, learned where the load is known: numerics.

The residual r of support.py eq. (1) low-passes the joint torque the arms'
model does not explain.  On a robot that is not its model that is the
external load plus a bias: the model's gravity error g_true(q) - g(q) (links
~10 % off in mass, ~1 cm in centre of mass), the friction the compensation
misses, the drives' error.  At a still posture the bias is a constant
torque; the support estimate reads it as load (3 N on a 14.7 N box for
link errors of 10 % and 1 cm) and the encoders' noise, through p = M v
and the gain K, as a per-sample noise of several newtons.

Where the load is known to be zero (free space: the pads at their standoff
before the switch) the residual IS the bias plus noise, so

    b <- b + (r - b) / min(n, n_max)                                    (1)

(a running mean of the last ~n_max samples; n counts the samples taken)
learns it at the posture, and r - b is the load afterwards.  The same
samples give the noise the estimate must be trusted with: the running
mean square of each deviation from its own learned mean (`mean_step` on
e^2), for the per-sample share and the window mean (a correlated noise
does not average out over T_k samples as 1/sqrt(T_k) says).

What the free-space mean cannot know is how the gravity error changes as
the posture moves away from where it was learned (the lift, the person's
pull).  It is linear in the links' parameters pi_i = (m_i, h_i = m_i c_i),
c_i the centre of mass in link i's frame:

    r_bias(q) = Y(q) dpi,     Y_i(q) = [J_v,i^T g,  -J_w,i^T [g]x R_i]         (2)

(`gravity_regressor`: the columns of link i; J_v,i, J_w,i the
translational and angular Jacobians of link i's origin, R_i its
orientation, g the gravity vector: Drake's generalized gravity force of
the true links less the model's, the sign of the residual).  With dpi ~ N(0,
Sigma) from the robot's stated errors (`parameter_covariance`:
relative mass std e, centre-of-mass std s per axis), the support's bias
change from the learned posture q_c to q has the std

    sigma_S(q) = sqrt(sum_i a^T dY_i Sigma_i dY_i^T a),  dY = Y(q) - Y(q_c)  (3)

(`support_bias_std`; a^T r = S, the support's row of support.pad_support,
`support_row`), which widens the window's sigma_w as an independent error:
the bias does not average out in the window.

Layer: numerics (numpy only).
"""

from __future__ import annotations

import numpy as np

#: The gravity vector, m/s^2 (the arms' model's).
GRAVITY = np.array([0.0, 0.0, -9.81])


def mean_step(mean, sample, count: int, max_count: int):
    """(mean, count) after one sample of eq. (1): a running mean of the
    last ~max_count samples (vectors elementwise)."""
    count = min(int(count) + 1, int(max_count))
    return mean + (np.asarray(sample, dtype=float) - mean) / count, count


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]],
                     [-w[1], w[0], 0.0]])


def gravity_regressor(jacobians, rotations,
                      gravity: np.ndarray = GRAVITY) -> np.ndarray:
    """Y (n x 4 L) of eq. (2): `jacobians` the L links' spatial Jacobians
    at their origins (6 x n each, [angular; translational], world),
    `rotations` their orientations R_i (3 x 3); columns [m_i, h_i (3)] per
    link."""
    g = np.asarray(gravity, dtype=float)
    gx = _skew(g)
    cols = []
    for J, R in zip(jacobians, rotations):
        J = np.asarray(J, dtype=float)
        cols.append(J[3:].T.dot(g)[:, None])
        cols.append(-J[:3].T.dot(gx).dot(R))
    return np.hstack(cols)


def parameter_covariance(masses, coms, mass_error: float,
                         com_error_m: float) -> np.ndarray:
    """Sigma (4 L x 4 L, block diagonal) of dpi = (dm_i, dh_i) per link for
    dm_i ~ N(0, (e m_i)^2) and dc_i ~ N(0, s^2 I) independent (to first
    order dh = dm c + m dc)."""
    masses = np.asarray(masses, dtype=float)
    L = masses.size
    out = np.zeros((4 * L, 4 * L))
    for i, (m, c) in enumerate(zip(masses, np.asarray(coms, dtype=float))):
        vm = (mass_error * m) ** 2
        block = np.zeros((4, 4))
        block[0, 0] = vm
        block[0, 1:] = block[1:, 0] = vm * c
        block[1:, 1:] = vm * np.outer(c, c) + (m * com_error_m) ** 2 * np.eye(3)
        out[4 * i:4 * i + 4, 4 * i:4 * i + 4] = block
    return out


def support_row(J_blk: np.ndarray, ridge: float = 1e-6) -> np.ndarray:
    """a (n): S = a . r, support.pad_support's vertical sum as a linear
    map of the residual (the same ridge)."""
    e = np.zeros(J_blk.shape[0])
    e[5] = e[11] = 1.0
    x = np.linalg.solve(J_blk.dot(J_blk.T) + ridge * np.eye(J_blk.shape[0]),
                        e)
    return -J_blk.T.dot(x)


def support_bias_std(a: np.ndarray, Y: np.ndarray, Y_learned: np.ndarray,
                     covariance: np.ndarray) -> float:
    """sigma_S of eq. (3), N."""
    row = np.asarray(a, dtype=float).dot(np.asarray(Y) - np.asarray(Y_learned))
    return float(np.sqrt(max(row.dot(covariance).dot(row), 0.0)))

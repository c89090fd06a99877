"""A joint-space damping a 1 kHz controller can apply: numerics only.

A controller that samples v and holds its torque over the period h (plus
the robot's actuation delay) applies its damping explicitly.  On joint i
alone, with effective inertia I_i, the damper D_ii gives

    v_{k+1} = v_k - (h D_ii / I_i) v_{k-d}       (d: the ticks of delay)

which is stable only for h D_ii / I_i < 2 (d = 0) or < 1 (d = 1), whatever
the continuous-time damping ratio says.  A Cartesian damping mapped into
the joints, J^T D_c J, puts the pad's rotational damping on the last joint
in full: the iiwa's link 7 has I = 0.001 kg m^2, and 3 N m s/rad of
rotational damping plus 1 N m s/rad of joint damping is h D / I = 4, a
period-2 limit cycle at +-16 rad/s (the take-back's opening law, ideal robot
included; the momentum observers, which see it through any model error,
read it as tens of newtons on the pads).

`limit_damping` scales the damping matrix symmetrically, S D S with

    S_ii = min(1, sqrt(beta I_i / (h D_ii)))

so that every joint's own damping is at most beta I_i / h and the matrix
stays symmetric positive semi-definite; joints within the bound keep their
damping (their coupling to a limited joint is scaled by its S_jj alone).
beta = 0.5 is half the one-tick-delay bound.

Layer: numerics (numpy only).
"""

from __future__ import annotations

import numpy as np

#: The default h D / I bound: half the bound with one tick of delay.
DAMPING_BOUND = 0.5


def damping_scale(diagonal: np.ndarray, inertia: np.ndarray, h: float,
                  beta: float = DAMPING_BOUND) -> np.ndarray:
    """S_ii (n) of the module doc for the damping matrix's diagonal."""
    d = np.asarray(diagonal, dtype=float)
    limit = beta * np.asarray(inertia, dtype=float) / h
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.sqrt(np.where(d > limit, limit / d, 1.0))
    return s


def limit_damping(D: np.ndarray, inertia: np.ndarray, h: float,
                  beta: float = DAMPING_BOUND) -> np.ndarray:
    """S D S (n x n) of the module doc."""
    s = damping_scale(np.diag(D), inertia, h, beta)
    return D * np.outer(s, s)

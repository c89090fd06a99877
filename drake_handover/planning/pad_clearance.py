"""The waiting pads' clearance from the incoming box's grab faces.  Pure
Python floats (no Drake, no numpy: it runs at every planner substep).

Eq. (16) puts pad i at its grab point of the virtual object, x^v + o_i, with
o_i = +-(h + s + opening) a along the grab axis a (h the box's half width,
s the standoff).  While the virtual object lags the box (gamma < 1, or
x_IC not yet where the box stops), the box sits off x^v by d = x^e - x^v,
and along the axis by e = d . a.  Pad i's lateral place outside the box's
own face is then

    s_l = h + s + opening - e,      s_r = h + s + opening + e,

so a box that comes in to one side of x^v (a person stopping away from the
prior), or a turned box whose lag along its approach projects onto its
grab axis, can run its face into the pad waiting on that side.  The
clearance pushes each pad outward along the axis by

    push_i = w max(0, h + s + c f - s_i),                             (1)

c the clearance (`planner.face_clearance`), f = opening left / opening
(1 far away, 0 at the meeting), so that the push vanishes where the
virtual object meets the box and the closing starts from the standoff as
before.  The weight

    w = 1 - smoothstep((rho - R) / L),  rho = |d - (d . a) a|,          (2)

is 1 while the virtual object is within the box's reach R (the box's
half-diagonal across its grab axis) of the box across the axis, and 0 from
R + L (L = `planner.opening_distance`): a box still far away pushes no pad
(along its turned axis the lag of a distant box is tens of centimetres,
and a pad sent out that far arrives late).  Rates are analytic (the filter
and the virtual object give d and its rate; the opening gives f'), so
that the arms get (1)'s velocity as a feed-forward.

Layer: numerics.
"""

from __future__ import annotations

import math


def face_clearance(d, d_rate, axis, f: float, f_rate: float,
                   opening: float, clearance: float, radius: float,
                   taper: float):
    """The outward pushes of (1) and their rates.

    Args:
      d, d_rate: x^e - x^v and its rate (3 floats each, world, m, m/s).
      axis: the unit grab axis a (right -> left grab point).
      f, f_rate: the opening's fraction left in [0, 1] and its rate (1/s).
      opening: the full opening (m).  clearance: c of (1) (m; 0: no push).
      radius, taper: R and L of (2) (m; taper > 0).
    Returns (push_l, push_r, rate_l, rate_r): each pad's outward shift
    along its own outward axis (+a for the left pad, -a for the right),
    m, and its rate, m/s."""
    if clearance <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    a0, a1, a2 = axis
    e = d[0] * a0 + d[1] * a1 + d[2] * a2
    e_rate = d_rate[0] * a0 + d_rate[1] * a1 + d_rate[2] * a2
    # How much less than the opening still covers the clearance.
    m = (opening - clearance) * f
    m_rate = (opening - clearance) * f_rate
    g_l, g_r = e - m, -e - m                 # (1) without w
    if g_l <= 0.0 and g_r <= 0.0:
        return 0.0, 0.0, 0.0, 0.0
    p = (d[0] - e * a0, d[1] - e * a1, d[2] - e * a2)   # d across the axis
    rho = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2])
    u = (rho - radius) / taper
    if u >= 1.0:
        return 0.0, 0.0, 0.0, 0.0
    if u <= 0.0:
        w, w_rate = 1.0, 0.0
    else:
        w = 1.0 - u * u * (3.0 - 2.0 * u)
        p_rate = (d_rate[0] - e_rate * a0, d_rate[1] - e_rate * a1,
                  d_rate[2] - e_rate * a2)
        rho_rate = (p[0] * p_rate[0] + p[1] * p_rate[1]
                    + p[2] * p_rate[2]) / rho
        w_rate = -6.0 * u * (1.0 - u) * rho_rate / taper
    push_l = push_r = rate_l = rate_r = 0.0
    if g_l > 0.0:
        push_l = w * g_l
        rate_l = w_rate * g_l + w * (e_rate - m_rate)
    if g_r > 0.0:
        push_r = w * g_r
        rate_r = w_rate * g_r + w * (-e_rate - m_rate)
    return push_l, push_r, rate_l, rate_r

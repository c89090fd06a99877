"""Where the person will stop: the intercept point x_IC of eq. (14), estimated
from the mocap's filtered object motion.  Pure numpy (no Drake).

The paper (and `planner.intercept_xyz`) take x_IC as known beforehand.  A
hand-over is the person's choice of where to stop, so here the scenario's
point is only a PRIOR, and x_IC(t) is a state of the planner that goes to
where the box comes to rest:

    x_IC'' = w_n^2 (p* - x_IC) - 2 w_n x_IC'   (critically damped)     (1)

toward a target p*: the prior at first; while the box travels (filtered
speed at least `travel_speed` plus 3 standard deviations of the filter's
velocity per axis times sqrt(3), so that the filter's first samples, whose
velocity is still noise, do not count) for `travel_dwell_s`, toward the
prior (the prior ahead of it), the point of its line of travel nearest the
prior,

    p* = p + ((x_0 - p) . v / |v|^2) v,                              (2)

held when the box slows down (a point-to-point reach is close to a
straight line, Flash & Hogan 1985: where the person is heading across the
line is known from the motion, how far along it only from the prior); once
the filtered box has been at rest (speed < `rest_speed`) for `rest_dwell_s`, the caller checks
with the IK whether both arms can grasp it there (`needs_check`,
`record_check`), and

  * reachable: p* = p, the filtered box position, for as long as the box
    stays within `recheck_distance` of the point checked (it sways);
  * out of reach: after `out_of_reach_dwell_s` at rest, p* = the arms'
    safe point (where they started, away from the person);
  * the box moves on (farther than `recheck_distance`): p* stays where it
    was latched until the box travels again ((2)) or rests again (a
    hesitation is not a stop).

Without (2) (`travel_speed` 0) the waiting pads sit around the prior: a
person stopping 17 cm to one side of it ran the box's front face into the
pad waiting inside its footprint.

While the box moves in, x_IC stays where the best guess of its stop is
(the prior moved onto the box's line of travel, (2)), so the planner's gamma(x^e - x_IC)
keeps its meaning (how near the box is to where it will be handed over).
Wherever it comes to rest within reach, x_IC -> p exponentially and
gamma(x^e - x_IC) -> gamma(0) = 1: the virtual object meets the box there
(the authors' code reaches gamma = 1 by integrating gamma in time instead;
docs/paper_reading.md compares the two).  (1) keeps x_IC C^1 with known
x_IC' and x_IC'' (gamma's derivatives in eq. (14) need them), whatever
the target does.

Layer: numerics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class InterceptParams:
    """The numbers of eq. (1) and its target (scenario.planner)."""
    # The prior x_0 (3, world, m): planner.intercept_xyz.
    prior: tuple
    # w_n of eq. (1), rad/s (> 0).
    bandwidth: float = 4.0
    # The box is at rest below this speed, m/s (> 0).
    rest_speed: float = 0.05
    # How long the box must be at rest before its reach is checked, s.
    rest_dwell_s: float = 0.2
    # How long an unreachable box must rest before the arms go to safety, s.
    out_of_reach_dwell_s: float = 1.0
    # How far the box must move from the point checked to be checked again, m.
    recheck_distance: float = 0.05
    # The box travels above this speed, m/s: p* = (2) (0: p* stays at
    # the prior until the box rests).
    travel_speed: float = 0.15
    # ... for at least this long, s (a flicker of the filter is not travel).
    travel_dwell_s: float = 0.1


#: 3 sqrt(3): a speed significant at 3 sigma whatever its direction.
_SQRT3_3 = 3.0 * math.sqrt(3.0)

# reach: 0 not checked since the box last moved, 1 reachable, -1 not.
UNCHECKED, REACHABLE, OUT_OF_REACH = 0.0, 1.0, -1.0


class InterceptEstimator:
    """x_IC(t) of eq. (1) and the out-of-reach verdict.

    State (a flat list, `STATE_SIZE`): x_IC (3), x_IC' (3), rest_since (1,
    s; -1 while moving), reach (1: UNCHECKED/REACHABLE/OUT_OF_REACH), the
    rest point last checked (3), the latched target p* (3), travel_since
    (1, s; -1 while not travelling)."""

    STATE_SIZE = 15

    def __init__(self, params: InterceptParams, safe_point):
        self.params = params
        self._prior = [float(c) for c in params.prior]
        self._safe = [float(c) for c in np.asarray(safe_point, float)]
        wn = params.bandwidth
        self._k1, self._k2 = wn * wn, 2.0 * wn

    def initial_state(self) -> list:
        return [*self._prior, 0.0, 0.0, 0.0, -1.0, UNCHECKED,
                math.nan, math.nan, math.nan, *self._prior, -1.0]

    def needs_check(self, state, t: float) -> bool:
        """Whether the box has rested long enough, unchecked, for the IK."""
        return (state[7] == UNCHECKED and state[6] >= 0.0
                and t - state[6] >= self.params.rest_dwell_s)

    def record_check(self, state, p, reachable: bool) -> list:
        """`state` with the IK's verdict on rest point p."""
        s = list(state)
        s[7] = REACHABLE if reachable else OUT_OF_REACH
        s[8:11] = [float(p[0]), float(p[1]), float(p[2])]
        return s

    def step(self, state, h: float, t: float, p, v, v_std: float = 0.0):
        """Advance eq. (1) by h at time t for the filtered box (p, v) (lists
        of 3 floats; v_std: the filter's velocity std per axis, m/s).
        Returns (state, x_IC'' (3))."""
        c = self.params
        ic, icd = state[0:3], state[3:6]
        rest_since, reach, target = state[6], state[7], state[11:14]
        speed = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if speed < c.rest_speed:
            if rest_since < 0.0:
                rest_since = t
        else:
            rest_since = -1.0
        if reach != UNCHECKED:
            q = state[8:11]
            moved = math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2
                              + (p[2] - q[2]) ** 2)
            if moved > c.recheck_distance:
                reach = UNCHECKED
        travel_since = state[14]
        if c.travel_speed > 0.0 and speed >= c.travel_speed \
                + _SQRT3_3 * v_std:
            if travel_since < 0.0:
                travel_since = t
        else:
            travel_since = -1.0
        if reach == REACHABLE:
            target = [p[0], p[1], p[2]]
        elif (reach == UNCHECKED and travel_since >= 0.0
              and t - travel_since >= c.travel_dwell_s):
            x0 = self._prior                                    # eq. (2)
            s = ((x0[0] - p[0]) * v[0] + (x0[1] - p[1]) * v[1]
                 + (x0[2] - p[2]) * v[2]) / (speed * speed)
            if s > 0.0:                            # (the prior ahead)
                target = [p[0] + s * v[0], p[1] + s * v[1],
                          p[2] + s * v[2]]
        elif (reach == OUT_OF_REACH and rest_since >= 0.0
              and t - rest_since >= c.out_of_reach_dwell_s):
            target = self._safe
        (x, y, z), (xd, yd, zd), (tx, ty, tz) = ic, icd, target
        if (tx == x and ty == y and tz == z and xd == 0.0 and yd == 0.0
                and zd == 0.0):
            # At its target and at rest (the prior, through the approach):
            # eq. (1) changes nothing, exactly.
            return ([x, y, z, 0.0, 0.0, 0.0, rest_since, reach,
                     *state[8:11], tx, ty, tz, travel_since],
                    [0.0, 0.0, 0.0])
        k1, k2 = self._k1, self._k2
        ax = k1 * (tx - x) - k2 * xd
        ay = k1 * (ty - y) - k2 * yd
        az = k1 * (tz - z) - k2 * zd
        xd, yd, zd = xd + h * ax, yd + h * ay, zd + h * az
        return ([x + h * xd, y + h * yd, z + h * zd, xd, yd, zd, rest_since,
                 reach, *state[8:11], tx, ty, tz, travel_since],
                [ax, ay, az])

    @staticmethod
    def out_of_reach(state) -> bool:
        """Whether the arms are waiting for an unreachable box."""
        return state[7] == OUT_OF_REACH

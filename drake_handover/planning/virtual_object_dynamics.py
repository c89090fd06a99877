"""The virtual-object motion generator of Appendix A, eqs. (14)-(16).

Pure numpy (no Drake).  The Drake wrapper is `systems/virtual_object.py`.

State.  The virtual object is a POINT with a fixed orientation: its position
x^v in R^3 (the centre between its two grab points, world frame) and
velocity xd^v.  The paper puts the origin on the intercept point x_IC; here
x_IC may move (the planner estimates it from the person's motion,
`intercept.py`), so eq. (14) is written in the world frame with
y = x_IC + gamma (x^e - x_IC) (below).  The grab points are rigidly
attached, x_i^v = x^v + o_i, with o_i the offset from the object's centre to
grab point i pushed out by the standoff along the face normal; the offsets
are given each step (the Drake wrapper takes them from the measured grab
axis), so xd_i^v = xd^v and xdd_i^v = xdd^v.

Gains.  A1, A2 (object) and A1R, A2R (arms) are the paper's Hurwitz
matrices; we take them diagonal, A1 = -diag(a1), A2 = -diag(a2), with the
POSITIVE numbers a1 = w^2, a2 = 2 zeta w stored in the scenario.

Our reading of eqs. (14)-(16).  Write r = x^e - x_IC and
y = x_IC + gamma r (the paper's gamma x^e with x_IC as origin), so that
yd = xd_IC + gamma_dot r + gamma rd and ydd = xdd_IC + gamma rdd +
2 gamma_dot rd + gamma_ddot r: with x_IC fixed the first three terms of
(14) are exactly ydd.

* (16) is used as printed, with x_i the MEASURED pad state: the reference
  acceleration of arm i is
      xdd_i^d = xdd_i^v - A2R (xd_i^v - xd_i) - A1R (x_i^v - x_i),
  which drives the pad onto its grab point (e_i = x_i^v - x_i obeys
  edd_i = A2R ed_i + A1R e_i when the arm realises xdd_i^d).
* (15) and (16) substitute into each other circularly: with (16) inserted in
  (15), U_i = xdd_i^v = xdd^v identically, the arm's error cancels, and (14)
  collapses to xdd^v = ydd + A2 (xd^v - yd) + A1 (x^v - y) with no coupling
  at all.  We read the xdd_i^d of (15) as the FEED-FORWARD part xdd_i^v of
  (16) only, so U_i = xdd^v + c [A2R (xd_i^v - xd_i) + A1R (x_i^v - x_i)],
  with a coupling gain c >= 0 (c = 1 is (15) as printed).  The two xdd^v
  terms then cancel the factor 1/3 of (14) exactly (3 = 1 + number of arms),
  and (14) becomes
      xdd^v = ydd + A2 (xd^v - yd) + A1 (x^v - y)
              + c sum_i [A2R (xd_i^v - xd_i) + A1R (x_i^v - x_i)].
  Properties kept (all tested):
    1. with the arms on their grab points the coupling vanishes and
       x^v - gamma x^e obeys edd = A2 ed + A1 e: x^v -> gamma x^e
       exponentially; as gamma -> 1 the virtual object meets the real one;
    2. both arms track grab points of ONE rigid virtual object with the same
       error dynamics, so they arrive together;
    3. an arm that lags (x_i^v - x_i along the motion) adds a Hurwitz term
       pulling x^v back toward it: a held-back arm slows the virtual object,
       and the other arm with it.
* gamma is C^1, in (0, 1], grows as the object nears the intercept point
  (a function of r = ||x_o - x_IC||); its derivatives use the filtered object
  velocity and acceleration (`object_filter.ObjectFilter`) less x_IC's own.  Choices
  (`GAMMA_FUNCTIONS`): ``exp`` (the authors' exp(-k r^2)), ``rational``
  (1 / (1 + k r^2)), ``tanh`` (tanh(u) / u, u = sqrt(k) r), ``saturating``
  ((1 + (k r^2)^(n/2))^(-1/n), n = ``power``) and ``constant``.  With
  ``tanh`` and ``saturating``, gamma r rises monotonically to 1 / sqrt(k);
  with ``exp`` and ``rational`` it does not (docs/paper_reading.md says why
  that matters).

Integration is semi-implicit Euler at the planner's step (1 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_handover.errors import fail

GAMMA_FUNCTIONS = ("exp", "rational", "tanh", "saturating", "constant")


@dataclass(frozen=True)
class GammaFunction:
    """The coordination parameter gamma(r), r = x_o - x_IC."""
    # exp, rational, tanh, saturating or constant.
    kind: str = "exp"
    # k of exp(-k||r||^2) or 1/(1+k||r||^2), 1/m^2 (> 0); the authors' 0.1.
    gain: float = 0.1
    # gamma for kind=constant, in (0, 1].
    value: float = 0.5
    # n of kind=saturating (>= 4): the sharpness of its knee.
    power: float = 6.0

    def __post_init__(self):
        if self.kind not in GAMMA_FUNCTIONS:
            fail("gamma kind", self.kind, ", ".join(GAMMA_FUNCTIONS))
        if not self.gain > 0:
            fail("gamma gain", self.gain, "> 0")
        if not 0 < self.value <= 1:
            fail("gamma value", self.value, "(0, 1]")
        if not self.power >= 4:
            fail("gamma power", self.power, ">= 4")

    def __call__(self, r, rd=None, rdd=None):
        """(gamma, gamma_dot, gamma_ddot) given r and its time derivatives."""
        if self.kind == "constant":
            return self.value, 0.0, 0.0
        if self.kind == "tanh":
            r = np.asarray(r, float)
            rd = np.zeros(3) if rd is None else np.asarray(rd, float)
            rdd = np.zeros(3) if rdd is None else np.asarray(rdd, float)
            return _tanh_gamma(r, rd, rdd, self.gain)
        # Plain floats: this runs at every 1 kHz planner step.
        x, y, z = r if type(r) is list else _floats3(r)
        xd, yd, zd = (0.0, 0.0, 0.0) if rd is None else (
            rd if type(rd) is list else _floats3(rd))
        xa, ya, za = (0.0, 0.0, 0.0) if rdd is None else (
            rdd if type(rdd) is list else _floats3(rdd))
        rho = x * x + y * y + z * z              # ||r||^2
        rho_d = 2.0 * (x * xd + y * yd + z * zd)
        rho_dd = 2.0 * (xd * xd + yd * yd + zd * zd + x * xa + y * ya
                        + z * za)
        k = self.gain
        if self.kind == "exp":
            g = math.exp(-k * rho)
            g1, g2 = -k * g, k * k * g          # dg/drho, d2g/drho2
        elif self.kind == "saturating":
            # gamma = (1 + s^m)^(-1/(2m)), s = k rho, m = n / 2.
            m = 0.5 * self.power
            s = k * rho
            A = 1.0 + s**m
            c = -1.0 / (2.0 * m) - 1.0
            g = A ** (-1.0 / (2.0 * m))
            g1 = -0.5 * k * s ** (m - 1.0) * A**c
            g2 = -0.5 * k * k * s ** (m - 2.0) * A ** (c - 1.0) * (
                (m - 1.0) * A + c * m * s**m)
        else:  # rational
            s = 1.0 + k * rho
            g = 1.0 / s
            g1, g2 = -k / s**2, 2.0 * k * k / s**3
        # The authors' clip to [0, 1] (comparisons: min/max cost calls).
        g = 0.0 if g < 0.0 else (1.0 if g > 1.0 else g)
        return g, g1 * rho_d, g2 * rho_d**2 + g1 * rho_dd


def _floats3(v):
    """A 3-vector as three Python floats (a list of 3 floats: itself)."""
    if type(v) is list and len(v) == 3 and type(v[0]) is float:
        return v
    if isinstance(v, np.ndarray):
        return v.astype(float, copy=False).reshape(3).tolist()
    return [float(c) for c in v]


def _tanh_gamma(r, rd, rdd, k):
    """gamma = tanh(u) / u, u = sqrt(k) ||r||, and its time derivatives."""
    n = float(np.linalg.norm(r))
    sk = np.sqrt(k)
    u = sk * n
    if n < 1e-9:
        return 1.0, 0.0, -2.0 / 3.0 * k * float(rd @ rd)
    rr = float(r @ rd)
    u_d = sk * rr / n
    u_dd = sk * ((float(rd @ rd) + float(r @ rdd)) / n - rr * rr / n**3)
    if u < 1e-3:                                  # series about u = 0
        g = 1.0 - u * u / 3.0
        g1 = -2.0 * u / 3.0 + 8.0 * u**3 / 15.0
        g2 = -2.0 / 3.0 + 8.0 * u * u / 5.0
    else:
        T = np.tanh(u)
        S = 1.0 - T * T
        g = T / u
        g1 = (S * u - T) / (u * u)
        g2 = -2.0 * S * T / u - 2.0 * (S * u - T) / u**3
    return g, g1 * u_d, g2 * u_d * u_d + g1 * u_dd


def _rows(a) -> list:
    """(n, 3) as a list of 3-lists of Python floats."""
    return np.asarray(a, float).reshape(-1, 3).tolist()


def _diag3(name, value) -> np.ndarray:
    arr = np.asarray(value, float).reshape(-1)
    if arr.size == 1:
        arr = np.full(3, arr[0])
    if arr.size != 3 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        fail(name, value, "1 or 3 entries, each > 0")
    return arr


@dataclass(frozen=True)
class VirtualObjectParams:
    """Gains of eqs. (14)-(16): A1 = -diag(a1), etc. (positive numbers)."""
    # Object stiffness a1 (1/s^2) and damping a2 (1/s): A1, A2 of (14).
    a1: tuple = (16.0, 16.0, 16.0)
    a2: tuple = (8.0, 8.0, 8.0)
    # Arm tracking stiffness/damping: A1R, A2R of (15)-(16).
    a1r: tuple = (100.0, 100.0, 100.0)
    a2r: tuple = (20.0, 20.0, 20.0)
    # Coupling gain c of our reading of (15) (>= 0; 1 = as printed).
    coupling: float = 1.0
    # The coordination parameter.
    gamma: GammaFunction = field(default_factory=GammaFunction)
    # Clip of the reference accelerations, m/s^2 (> 0).
    max_accel: float = 20.0

    def __post_init__(self):
        for name in ("a1", "a2", "a1r", "a2r"):
            object.__setattr__(self, name, tuple(_diag3(name, getattr(self, name))))
        if not self.coupling >= 0:
            fail("coupling", self.coupling, ">= 0")
        if not self.max_accel > 0:
            fail("max_accel", self.max_accel, "> 0")


class _Floats3Attribute:
    """An attribute `name` kept as a list of 3 floats in `namel`, given
    and taken as an array."""

    def __set_name__(self, owner, name):
        self._list = name + "l"

    def __get__(self, obj, owner=None):
        return self if obj is None else np.array(getattr(obj, self._list))

    def __set__(self, obj, value):
        setattr(obj, self._list, _floats3(value))


class VirtualObject:
    """The virtual object of eq. (14) (reading above), with n_arms grab points.

    World coordinates throughout; the intercept point x_IC is `intercept`
    (fixed unless `set_intercept` moves it)."""

    def __init__(self, params: VirtualObjectParams, intercept, n_arms: int = 2):
        self.params = params
        self.n_arms = n_arms
        self._a1r = np.asarray(params.a1r)
        self._a2r = np.asarray(params.a2r)
        self._a1l, self._a2l = list(params.a1), list(params.a2)
        self._a1rl, self._a2rl = list(params.a1r), list(params.a2r)
        # x^v, xd^v, xdd^v (world): lists of 3 Python floats (`x`, `v`,
        # `a` give and take them as arrays).
        self.xl, self.vl, self.al = [0.0] * 3, [0.0] * 3, [0.0] * 3
        self.set_intercept(intercept)
        self.gamma = 0.0

    x = _Floats3Attribute()
    v = _Floats3Attribute()
    a = _Floats3Attribute()

    # -- state -----------------------------------------------------------
    def set_intercept(self, position, velocity=None, acceleration=None):
        """x_IC and its first two time derivatives (world; None: 0)."""
        self._ic = _floats3(position)
        self._icd = [0.0] * 3 if velocity is None else _floats3(velocity)
        self._icdd = ([0.0] * 3 if acceleration is None
                      else _floats3(acceleration))

    @property
    def intercept(self) -> np.ndarray:
        """x_IC (world)."""
        return np.array(self._ic)

    def reset(self, position_world, velocity=None):
        self.x = np.asarray(position_world, float)
        self.v = np.zeros(3) if velocity is None else np.asarray(velocity, float)
        self.a = np.zeros(3)

    @property
    def position(self) -> np.ndarray:
        """x^v in the world frame."""
        return np.array(self.xl)

    # -- dynamics --------------------------------------------------------
    def acceleration(self, xe_world, xe_dot, xe_ddot, offsets, pads, pad_vels,
                     active=None) -> np.ndarray:
        """xdd^v of eq. (14) with U_i of our reading of (15).

        offsets, pads, pad_vels: (n_arms, 3) grab offsets o_i, measured pad
        positions (world) and velocities.  active: (n_arms,) bools, an arm
        whose pad state is unknown contributes no coupling."""
        return np.array(self._acceleration(
            _floats3(xe_world), _floats3(xe_dot), _floats3(xe_ddot),
            _rows(offsets), _rows(pads), _rows(pad_vels), active))

    # The arithmetic of eqs. (14)-(15) on Python floats, component by
    # component; lists of 3 floats in and out.
    def _acceleration(self, xe, xd, xa, offsets, pads, pad_vels, active):
        ic, icd, icdd = self._ic, self._icd, self._icdd
        r = [xe[0] - ic[0], xe[1] - ic[1], xe[2] - ic[2]]
        rd = [xd[0] - icd[0], xd[1] - icd[1], xd[2] - icd[2]]
        rdd = [xa[0] - icdd[0], xa[1] - icdd[1], xa[2] - icdd[2]]
        g, gd, gdd = self.params.gamma(r, rd, rdd)
        self.gamma = g
        x, v = self.xl, self.vl
        total = self._coupling(x, v, offsets, pads, pad_vels, active)
        a1, a2, c = self._a1l, self._a2l, self.params.coupling
        acc = [0.0, 0.0, 0.0]
        for k in range(3):
            # y = x_IC + gamma r and its derivatives.
            y = ic[k] + g * r[k]
            yd = icd[k] + gd * r[k] + g * rd[k]
            ydd = icdd[k] + g * rdd[k] + 2.0 * gd * rd[k] + gdd * r[k]
            acc[k] = (ydd - a2[k] * (v[k] - yd) - a1[k] * (x[k] - y)
                      + c * total[k])
        return acc

    def _coupling(self, x, v, offsets, pads, pad_vels, active):
        a1r, a2r = self._a1rl, self._a2rl
        total = [0.0, 0.0, 0.0]
        for i in range(self.n_arms):
            if active is not None and not active[i]:
                continue
            o, p, pv = offsets[i], pads[i], pad_vels[i]
            for k in range(3):
                e = x[k] + o[k] - p[k]              # x_i^v - x_i
                ed = v[k] - pv[k]
                total[k] = total[k] - (a2r[k] * ed + a1r[k] * e)
        return total

    def step(self, dt, xe_world, xe_dot, xe_ddot, offsets, pads, pad_vels,
             active=None) -> None:
        """Advance x^v by dt (semi-implicit Euler)."""
        self.step_floats(dt, _floats3(xe_world), _floats3(xe_dot),
                         _floats3(xe_ddot), _rows(offsets), _rows(pads),
                         _rows(pad_vels), active)

    def step_floats(self, dt, xe, xd, xa, offsets, pads, pad_vels,
                    active=None) -> None:
        """`step` with x^e, its derivatives (lists of 3 floats) and the
        arms' rows (lists of 3-lists) already as Python floats."""
        a0, a1, a2 = self._acceleration(xe, xd, xa, offsets, pads, pad_vels,
                                        active)
        n = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        limit = self.params.max_accel
        if n > limit:
            a0, a1, a2 = a0 * (limit / n), a1 * (limit / n), a2 * (limit / n)
        x, v = self.xl, self.vl
        v = [v[0] + dt * a0, v[1] + dt * a1, v[2] + dt * a2]
        self.al = [a0, a1, a2]
        self.vl = v
        self.xl = [x[0] + dt * v[0], x[1] + dt * v[1], x[2] + dt * v[2]]

    # -- the arms' references -------------------------------------------
    def grab_point(self, offset) -> np.ndarray:
        """x_i^v in the world frame."""
        return self.position + np.asarray(offset, float)

    def arm_reference(self, offset, pad, pad_vel):
        """(x_i^v, xd_i^v, xdd_i^d) for arm i: eq. (16) on the measured pad."""
        xv = self.grab_point(offset)
        e = xv - np.asarray(pad, float)
        ed = self.v - np.asarray(pad_vel, float)
        acc = self.a + self._a2r * ed + self._a1r * e
        return xv, self.v.copy(), _clip_norm(acc, self.params.max_accel)


def _clip_norm(vec, limit):
    n = math.sqrt(float(vec @ vec))
    return vec if n <= limit else vec * (limit / n)


def grab_offsets(grab_points, half_width, standoff):
    """o_i for the two grab points (rows: left, right) from measured points.

    The grab axis is the unit vector from the right to the left grab point;
    the left offset is +(half_width + standoff) along it, the right one minus
    that.  Returns (offsets (2, 3), axis (3,))."""
    g = np.asarray(grab_points, float).reshape(2, 3)
    axis = g[0] - g[1]
    n = np.linalg.norm(axis)
    axis = np.array([0.0, 1.0, 0.0]) if n < 1e-9 else axis / n
    reach = half_width + standoff
    return np.stack([reach * axis, -reach * axis]), axis

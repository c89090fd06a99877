"""Grip-load coupling: the squeeze follows the load the pads measure.

The QP of eq. (27) (grasp_qp.py) keeps the MODEL-predicted pad wrenches
F = B u1c + c inside the friction cones.  The model knows the box's weight
and the planned motion, not an unknown push: a 50 N push on a 1.5 kg box
needs ~26 N of shear per pad, and the model's squeeze (the weight's, at the
QP's friction margin) lets the box slide 27-44 mm in the grip.

A person's grip force follows the load force (grip-load coupling: it rises
with the load and relaxes after it).  The robots have no force sensor, so
the load is the momentum observer's (support.py eq. (1)): the pads'
wrenches on the box F_obs (12, [m; f] per pad, world) that explain the
arms' external joint torque, from the encoders and the commanded torque.
The observer is a first-order low-pass of the true wrenches with bandwidth
K (r_dot = K (tau_ext - r)), so it is compared with the model's prediction
at the applied u1c through the same filter,

    F_f <- F_f + K h (B u1c + c - F_f)       (F_f = 0 when F_obs starts)  (1)

and the difference

    d = F_obs - F_f  ~  lowpass_K(F_true - F_model)                      (2)

is what the model misses: a push, the arms' reaction to the unplanned
motion it causes (the pads' split of the load and their moments: a push
along the faces tilts a pad on the face, which the CoP limits of eq. (27)
must then hold), a person still holding the box, a wrong mass.  All 12
components, not only the object wrench G d, and the load case keeps the
torsion and CoP rows of eq. (27) (docs/paper_reading.md, "Why the code
is as it is").  The observed tilt moments (~6 N m per pad
under a 50 N push along the faces, hold job) are what drive the squeeze to
f_max: |m| <= d f_z with d = 2 cm.  Matching the filter keeps the current
u1c out of d (it enters only lagged, through F_f and F_obs alike), so the
squeeze does not chase its own echo.  The QP then holds a second LOAD CASE

    F_load = B u1c + c + d_hat                                           (3)

inside the cones at `load_friction_margin` (the first case, the model's
alone, keeps `friction_margin`): the squeeze never drops below the model's,
and rises where the observed load needs more (a person holding part of the
weight needs less, and changes nothing).

d_hat is d through a peak hold with a ramp-down (`envelope_step`): a load
that grows is taken at once; one that goes away is let go exponentially
with the time constant `ramp_down_s`,

    d_hat <- d                                  if |d|_f >= |d_hat|_f
    d_hat <- d + (d_hat - d) exp(-h / ramp_down_s)   otherwise,          (4)

(|.|_f: the norm of the pads' forces), so the squeeze outlasts a push by
about `ramp_down_s` instead of dropping while the box still rocks, and a
repeated push finds the grip still firm.

Layer: numerics (numpy only).
"""

from __future__ import annotations

import math

import numpy as np


def prediction_filter_step(F_f: np.ndarray, F_pred: np.ndarray,
                           gain: float, h: float) -> np.ndarray:
    """F_f after one period h, eq. (1) (F_pred: the model's pad wrenches
    at the applied u1c over that period)."""
    return F_f + (gain * h) * (np.asarray(F_pred, dtype=float) - F_f)


def unmodelled_wrenches(F_observed: np.ndarray,
                        F_filtered: np.ndarray) -> np.ndarray:
    """d of eq. (2) (12); NaN where F_obs is."""
    return np.asarray(F_observed, dtype=float) - F_filtered


def _force_norm2(w: np.ndarray) -> float:
    """|.|_f^2 of eq. (4): the squared norm of the pads' forces (12), on
    floats."""
    _, _, _, a, b, c, _, _, _, d, e, f = w.tolist()
    return a * a + b * b + c * c + d * d + e * e + f * f


def envelope_step(held: np.ndarray, d: np.ndarray, h: float,
                  ramp_down_s: float) -> np.ndarray:
    """d_hat after one period h, eq. (4).  A non-finite d (no estimate)
    ramps d_hat down toward zero.  (Plain float checks: this runs every
    tick of the contact controller.)"""
    d = np.asarray(d, dtype=float)
    held = np.asarray(held, dtype=float)
    if not math.isfinite(float(d.sum())):       # a NaN or inf in d
        return held * math.exp(-h / ramp_down_s)
    if _force_norm2(d) >= _force_norm2(held):
        return d.copy()
    return d + (held - d) * math.exp(-h / ramp_down_s)

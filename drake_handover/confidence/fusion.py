"""Two senses, one confidence: the pads' contact evidence from
the arms' own momentum observer, fused with the mocap window's P of
eq. (8).  Numerics only; the systems are systems/contact_observer.py (the
observer and the pads' normal forces) and systems/fused_confidence.py
(the rules below on their outputs).

**The pad's normal force.**  The momentum observer (support.py eq. (1))
gives r ~ tau_ext, the arm's external joint torque (7 per arm).  A box
face pressing on the pad is, at the pad's origin, a force F (3) on the
box: tau_ext = -J_v^T F (J_v the pad origin's translational Jacobian,
3 x 7).  The least-squares force F = -(J_v J_v^T)^-1 J_v r
(`pad_force`) and its component along the pad's normal z (which points
into the face), f_n = z . F, is the evidence: f_n > 0 is the pad pushing
into the face.  The 7 - 3 = 4 joint torques the force does not explain
are the fit residual; a bump on an upper link (its origin on its own
joint axis) leaves the wrist joints' residual ~0 and shows as a force of
arbitrary direction on ONE pad, which is why every rule below needs both
pads.

**The fused per-pad confidence** (`fused_log_odds`).  Hypotheses C (the
pad on its face, the contact set of eq. (8)) and O (open).  The mocap
window's P_i is the posterior of C under a flat prior on the gap; the
observer's noise is independent of the mocap's given the state, so by
Bayes

    logit P(C | mocap, force) = logit P_i + log LR_f,

with LR_f = p(f_n | C) / p(f_n | O).  Each term is bounded, as the
log-likelihood ratio of an epsilon-contaminated model is (with
probability eps a source is uninformative: |log LR| <= log(1/eps)):
logit P_i to [-mocap_floor, mocap_cap], because P_i assumes a gap
constant over its window, which a closing pad is not (at 3 mm noise the
evidence-sized window of 134 samples read P_i = 1e-300 for 0.14 s after
the touch; under 90 % occlusion near the pads even a 15-sample window
spans 0.6 s and read logit P_i = -700 to -10 for 0.28 s after it); the
fused rule reads P_i of its own short window (`fusion_window`).  With
the defaults (force cap 12 / 5, mocap cap 10 / 6, delta_p = 0.99, logit
4.6) the entry needs, on both pads:
  * a force near f_c (log LR_f >= 10.6) unless the mocap is confident of
    contact: the mocap's "open" alone (-6) cannot veto a grasp both
    pads feel, which is what makes the rule prompt when the mocap is
    noisy, lagging or blind;
  * the mocap confident of contact (logit P_i >= 9.6) when the force is
    absent (-5): no entry on a force-less pad unless the mocap is sure.
Where the mocap says "far", the supervisor does not close (the closing
gate reads the mocap), and outside CLOSING and CONTACT the force is no
evidence at all (systems/fused_confidence.py).  Under O the normal force is the
observer's noise, N(0, sigma_f^2) (sigma_f calibrated: docs/
paper_reading.md); under C the pad pushes with at least f_c.  The
Gaussian ratio of means f_c and 0 on the force clipped at f_c,

    log LR_f = (f_c / sigma_f^2) (min(f_n, f_c) - f_c / 2),

is then clipped to [-cap_open, cap_contact]: a force beyond f_c is no
more evidence than f_c (a bump is not a firmer grasp), and the caps bound
what an unmodelled bias (the model's error under fast motion, the honest
robot's) can do.  The selector decides on P = min_i P_i(fused), so both
pads must be confident, entry and exit alike.

**Observer-only alternatives** (what a Franka or KUKA user would do):
`hysteresis_step` (enter when both pads' f_n > f_on, leave when one pad's
f_n < f_off) and `cusum_step` (per pad, Page's CUSUM of the mean shift
0 -> f_c in f_n / sigma_f: enter when both pads' upper sums exceed h,
leave when one pad's lower sum does).

Layer: numerics (numpy, math).
"""

from __future__ import annotations

import math

import numpy as np

#: What the hand-over's confidence rule decides on (`rule.evidence`): the
#: mocap window alone, fused with the arms' observer, or the observer alone
#: (two levels, or a CUSUM).  The registry of the choice.
EVIDENCE = ("mocap", "fused", "observer_hysteresis", "observer_cusum")
#: logit of a probability, clipped where P is 0 or 1 (float64 ends).
LOGIT_CAP = 700.0


def logit(p: float) -> float:
    """log(p / (1 - p)), +-LOGIT_CAP at 1 and 0; NaN stays NaN."""
    if not p > 0.0:
        return -LOGIT_CAP if p == p else math.nan
    if not p < 1.0:
        return LOGIT_CAP
    return max(-LOGIT_CAP, min(LOGIT_CAP, math.log(p) - math.log1p(-p)))


def expit(x: float) -> float:
    """1 / (1 + exp(-x)), without overflow."""
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


def pad_force(J_v: np.ndarray, r: np.ndarray):
    """(F, residual): the force (3) on the box at the pad's origin that
    explains the arm's external torque r = -J_v^T F in least squares, and
    the joint torque it leaves unexplained, r + J_v^T F (7).  J_v: 3 x 7."""
    A = J_v.dot(J_v.T)
    F = -np.linalg.solve(A + 1e-9 * np.eye(3), J_v.dot(r))
    return F, r + J_v.T.dot(F)


def force_log_lr(force: float, contact_force: float, noise: float,
                 cap_contact: float, cap_open: float) -> float:
    """log LR_f of the module doc: (f_c / s^2)(min(f, f_c) - f_c / 2),
    clipped to [-cap_open, cap_contact]; 0 for a NaN force (no evidence)."""
    if force != force:
        return 0.0
    llr = contact_force / (noise * noise) * (
        min(force, contact_force) - 0.5 * contact_force)
    return max(-cap_open, min(cap_contact, llr))


def fused_log_odds(probability: float, force: float, contact_force: float,
                   noise: float, cap_contact: float, cap_open: float,
                   mocap_cap: float, mocap_floor: float) -> float:
    """clip(logit P_i, -mocap_floor, mocap_cap) + log LR_f (module doc):
    the fused log-odds of one pad."""
    lm = max(-mocap_floor, min(mocap_cap, logit(probability)))
    return lm + force_log_lr(force, contact_force, noise, cap_contact,
                             cap_open)


def hysteresis_step(latched: bool, forces, on: float, off: float) -> bool:
    """The two-level rule on the pads' normal forces: from open, contact
    when every pad's f_n > on; from contact, open when one pad's f_n <
    off (NaN keeps the latch)."""
    if any(f != f for f in forces):
        return latched
    if not latched:
        return all(f > on for f in forces)
    return not any(f < off for f in forces)


def cusum_step(up: float, down: float, force: float, shift: float,
               noise: float):
    """One step of the two one-sided CUSUMs of one pad (module doc):
    (up, down) after the sample f_n, each the log-likelihood ratio of
    the mean shift 0 -> shift (up) and back (down) in units of f_n /
    noise, reset at 0.  A NaN sample changes nothing."""
    if force != force:
        return up, down
    z = shift / (noise * noise) * (force - 0.5 * shift)
    return max(0.0, up + z), max(0.0, down - z)

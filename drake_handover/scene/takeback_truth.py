"""The take-back's ground truth: the metrics' vocabulary on top
of scene/truth.py, from the plant's contact results and logged states
(never from the controllers' view).

  pad_rotations     R_WP of both pads per log sample, (T, 2, 3, 3)
  robot_support     the vertical force the pads truly exert on the box, N
                    (the pad-frame true wrenches rotated to the world)
  takeback_metrics  release_delay_s (the robots' release minus the first
                    moment, after the person takes hold, the person truly
                    carries >= carried_fraction of the weight: 1 - the
                    robots' true share), false_release (a release while
                    the person carries < false_fraction), dropped, the
                    tug of war (peak pad force and the time the robots pull
                    down while the person pulls up, from that moment until
                    both pads lose contact), exit_delay_s (the selector's
                    exit minus the first moment after the release that
                    neither pad touches), success
  estimator_error   the support estimate against the truth

Layer: numerics.
"""

from __future__ import annotations

import math

import numpy as np

from drake_handover.scene import truth as gt
from drake_handover.scene.plant import make_arms_plant


def pad_rotations(scenario, robot: np.ndarray) -> np.ndarray:
    """R_WP (T, 2, 3, 3) of the pads for logged robot states (28, T)."""
    arms = make_arms_plant(scenario)
    plant, ctx = arms.plant, arms.plant.CreateDefaultContext()
    nq = plant.num_positions()
    out = np.zeros((robot.shape[1], 2, 3, 3))
    for k in range(robot.shape[1]):
        plant.SetPositions(ctx, robot[:nq, k])
        for i, frame in enumerate(arms.pads):
            out[k, i] = frame.CalcPoseInWorld(ctx).rotation().matrix()
    return out


def robot_support(true_wrenches: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The pads' total vertical force on the box (T,), N: the pad-frame
    forces (true_wrenches (12, T), [m, f] per pad) rotated by R (T, 2, 3,
    3) to the world, z summed."""
    total = np.zeros(true_wrenches.shape[1])
    for i in range(2):
        f = true_wrenches[6 * i + 3:6 * i + 6].T          # (T, 3)
        total += np.einsum("tj,tj->t", R[:, i, 2, :], f)
    return total


def pad_force_norms(true_wrenches: np.ndarray) -> np.ndarray:
    """|f| of each pad (T, 2), N."""
    return np.stack([np.linalg.norm(true_wrenches[6 * i + 3:6 * i + 6],
                                    axis=0) for i in range(2)], axis=1)


def _at(t: np.ndarray, values: np.ndarray, time: float):
    k = max(0, int(np.searchsorted(t, time, side="right")) - 1)
    return values[k]


def takeback_metrics(t, person_share, touch, norms, robot_share, t_engaged,
                     t_release, t_exit, box_z, box_hand_distance, *,
                     carried_fraction=0.7, false_fraction=0.3,
                     drop_m=0.03, hold_m=0.05) -> dict:
    """The module doc's metrics.  t (T,); person_share = 1 - robot_share
    (T,); touch (T, 2) bool; norms (T, 2) pad forces; t_engaged, t_release,
    t_exit (None when absent); box_z (T,); box_hand_distance (T,): the box
    centre from the person's hand target."""
    after_grip = (t >= t_engaged) if t_engaged is not None else \
        np.zeros_like(t, bool)
    t_carry = gt.first_time(t, after_grip & (person_share
                                             >= carried_fraction))
    delay = (t_release - t_carry if t_release is not None
             and t_carry is not None else None)
    false = bool(t_release is not None and
                 _at(t, person_share, t_release) < false_fraction)
    t_lost = None
    if t_release is not None:
        t_lost = gt.first_time(t, (t >= t_release) & ~touch.any(axis=1))
    exit_delay = (t_exit - t_lost if t_exit is not None and t_lost is not None
                  else None)
    dropped = False
    if t_release is not None:
        z_rel = _at(t, box_z, t_release)
        after = t >= t_release
        dropped = bool(np.any(box_z[after] < z_rel - drop_m)
                       or box_hand_distance[-1] > hold_m)
    tug_peak, tug_s = None, 0.0
    if t_carry is not None:
        end = t_lost if t_lost is not None else t[-1]
        w = (t >= t_carry) & (t <= end)
        if w.any():
            tug_peak = float(norms[w].max())
            dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
            tug_s = float(np.sum(w & (robot_share < 0.0)) * dt)
    success = bool(t_release is not None and not false and not dropped
                   and t_exit is not None and exit_delay is not None
                   and exit_delay >= 0.0)
    return {"success": success, "release_delay_s": delay,
            "false_releases": int(false), "dropped": dropped,
            "exit_delay_s": exit_delay,
            "exit_before_open": bool(exit_delay is not None
                                     and exit_delay < 0.0),
            "tug_peak_force_n": tug_peak, "tug_pull_down_s": tug_s,
            "person_carries_time_s": t_carry, "pads_lost_time_s": t_lost,
            "person_share_at_release": (None if t_release is None else float(
                _at(t, person_share, t_release)))}


def estimator_error(t, estimate, truth, t0: float, t1: float) -> dict:
    """RMS, max and p95 of |estimate - truth| over [t0, t1] (None if the
    window is empty)."""
    w = (t >= t0) & (t <= t1) & np.isfinite(estimate)
    if not w.any():
        return {"rms": None, "max": None, "p95": None, "samples": 0}
    e = np.abs(np.asarray(estimate)[w] - np.asarray(truth)[w])
    return {"rms": float(math.sqrt(np.mean(e ** 2))), "max": float(e.max()),
            "p95": float(np.percentile(e, 95)), "samples": int(w.sum())}

"""The hold job's metrics and series from its logs and the ground truth:
`compute_metrics`.

Layer: jobs (the hold job's own; reads its parts, never another job).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from drake_handover.scene import truth as gt
from drake_handover.systems.projected_inverse_dynamics import QP_STATUS

if TYPE_CHECKING:
    from drake_handover.jobs.hold import HoldDiagram


def _nan(value):
    return float("nan") if value is None else value

def compute_metrics(hd: HoldDiagram, context, wall_s: float,
                    sim_s: float = None) -> tuple:
    """metrics (dict) and series (dict of arrays) of a (partial) run."""
    sc, h = hd.scenario, hd.scenario.hold
    sim_s = float(sc.duration_s) if sim_s is None else sim_s
    logs = {k: v.FindLog(context) for k, v in hd.logs.items()}
    t = logs["robot"].sample_times()
    robot, box = logs["robot"].data(), logs["box"].data()
    pred, true = logs["predicted"].data(), logs["true_wrenches"].data()
    status = logs["status"].data()
    released = (logs["released"].data()[0] > 0.5 if "released" in logs
                else np.zeros_like(t, dtype=bool))
    t_release = gt.first_time(t, released)
    t_ref = ((t_release if t_release is not None else h.switch_time_s + 0.5)
             + sc.metrics.slip_reference_delay_s)
    t_place_end = h.carry_start_s + h.carry_duration_s + h.lower_duration_s
    offsets = gt.true_geometry(sc, robot, box).box_in_pads
    slip = gt.slip_series(t, offsets, t_ref)
    slip_m = _nan(gt.window_max(t, slip, t_ref, t_place_end))
    hold_window = (t >= t_ref) & (t <= h.carry_start_s)
    slip_hold = _nan(gt.window_max(t, slip, t_ref, h.carry_start_s))
    # Dropped: the box left the grasp (its centre more than
    # metrics.drop_slip_m from where it sat between the pads) at any time
    # after the reference.
    lost = slip > sc.metrics.drop_slip_m
    after = t >= t_ref
    dropped = gt.dropped(slip, after, sc.metrics.drop_slip_m)
    pushes = sc.operator.pushes
    held_after_push = None
    if pushes and t_release is not None:
        t_push_end = t_release + max(p.time_s + p.duration_s for p in pushes)
        after_push = (t >= t_push_end) & (t <= min(t_push_end + 1.0,
                                                   h.carry_start_s))
        held_after_push = bool(after_push.any() and not np.any(lost[after_push]))
    # Predicted vs true normal force, from the reference on, while the box
    # hangs in the grasp: until it first comes within 5 mm of resting on
    # the table (the table's contact is not in the controller's model; the
    # touch-down transient is reported separately).
    fz_pred = pred[[5, 11]]
    fz_true = true[[5, 11]]
    near_table = (t >= h.carry_start_s) & (box[6] < hd.z_rest + 0.005)
    t_touch = gt.first_time(t, near_table)
    t_free_end = t_place_end if t_touch is None else t_touch
    err_all = np.abs(fz_pred - fz_true)
    err_window = after & (t < t_free_end)
    force_err = err_all[:, err_window]
    max_err = float(force_err.max()) if force_err.size else float("nan")
    place_window = after & (t >= t_free_end) & (t <= t_place_end + 0.5)
    max_err_place = (float(err_all[:, place_window].max())
                     if place_window.any() else None)
    # The grip-load observer's pads' forces against the true ones (world
    # frame), while the box hangs in the grasp before the carry: RMS over
    # both pads of |f_obs - f_true|, N.
    observer_rms = None
    if "observed" in logs:
        forces = [3, 4, 5, 9, 10, 11]
        obs = logs["observed"].data()[forces]
        world_true = logs["world_wrenches"].data()[forces]
        w = hold_window & np.all(np.isfinite(obs), axis=0)
        if w.any():
            d = (obs[:, w] - world_true[:, w]).reshape(2, 3, -1)
            observer_rms = float(np.sqrt(np.mean(np.sum(d ** 2, axis=1))))
    p_final = box[4:7, -1]
    final_status = status[:, -1]
    squeeze = fz_true[:, hold_window] if hold_window.any() else fz_true
    metrics = {
        "slip_m": slip_m,
        "slip_hold_m": slip_hold,
        "dropped": dropped,
        "held_after_push": held_after_push,
        "place_error_m": gt.place_error(p_final, sc.world.place_target_xy),
        "place_height_error_m": float(p_final[2] - hd.z_rest),
        "max_predicted_vs_true_normal_force_error_N": max_err,
        "mean_predicted_vs_true_normal_force_error_N":
            float(force_err.mean()) if force_err.size else float("nan"),
        "max_normal_force_error_at_touchdown_N": max_err_place,
        "observer_force_rms_error_N": observer_rms,
        "table_touch_time_s": t_touch,
        "qp_failures": int(final_status[QP_STATUS["failures"]]),
        "saturated_steps": int(final_status[QP_STATUS["saturated_steps"]]),
        "release_time_s": t_release,
        "switch_time_s": float(h.switch_time_s),
        "mean_squeeze_N": float(squeeze.mean()),
        "mean_predicted_squeeze_N": float(
            fz_pred[:, hold_window].mean() if hold_window.any() else
            fz_pred.mean()),
        "box_final_xyz": p_final.tolist(),
        "sim_time_s": sim_s,
        "wall_time_s": wall_s,
        "real_time_factor": sim_s / wall_s if wall_s > 0 else None,
        "time_step_s": float(sc.plant.time_step),
        "contact_model": sc.plant.contact_model,
        "discrete_contact_approximation":
            sc.plant.discrete_contact_approximation,
        "qp_cone": sc.grasp.cone,
    }
    series = {"t": t, "slip": slip, "fz_pred": fz_pred, "fz_true": fz_true,
              "box_z": box[6], "box_xyz": box[4:7],
              "desired_xyz": logs["desired"].data()[:3],
              "pred": pred, "true": true, "t_release": t_release,
              "mode": logs["mode"].data()[0]}
    return metrics, series

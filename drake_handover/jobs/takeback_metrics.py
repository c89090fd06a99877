"""The take-back's metrics and series from its logs and the ground truth
(scene/takeback_truth.py): `compute_metrics`.

Layer: jobs (the take-back job's own; reads its parts, never another job).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from drake_handover.scene import truth as gt
from drake_handover.scene import takeback_truth as tt
from drake_handover.scene.outcome import takeback_failure_reason

if TYPE_CHECKING:
    from drake_handover.jobs.takeback import TakebackParts


def compute_metrics(parts: TakebackParts, context, wall_s: float,
                    sim_s: float):
    """metrics (dict) and series (dict of arrays) of a (partial) run."""
    sc, tb = parts.scenario, parts.scenario.takeback
    d = {k: v.FindLog(context).data() for k, v in parts.logs.items()}
    t = parts.logs["robot"].FindLog(context).sample_times()
    weight = parts.support.params.weight
    R = tt.pad_rotations(sc, d["robot"])
    S_true = tt.robot_support(d["true_wrenches"], R)
    robot_share = S_true / weight
    person_share = 1.0 - robot_share
    touch = gt.touching(d["true_wrenches"], sc.metrics.touch_force_n)
    norms = tt.pad_force_norms(d["true_wrenches"])
    sup_ctx = parts.supervisor.GetMyContextFromRoot(context)
    path = parts.taker.path
    rel, ext = (parts.supervisor.release_time(sup_ctx),
                parts.supervisor.exit_time(sup_ctx))
    t_release = None if np.isnan(rel) else rel
    t_exit = None if np.isnan(ext) else ext
    t_engaged = gt.first_time(t, d["engaged"][0] > 0.5)
    box = d["box"][4:7]
    dist = np.linalg.norm(box - d["hand"], axis=0)
    m = tt.takeback_metrics(t, person_share, touch, norms, robot_share,
                            t_engaged, t_release, t_exit, box[2], dist,
                            drop_m=sc.metrics.drop_slip_m)
    # The robots against the people's hands (HandoverSim: any contact fails).
    m.update(gt.hand_contacts(
        parts.logs["hand_clearance"].FindLog(context).sample_times(),
        d["hand_clearance"][0]))
    m["success"] = bool(m["success"] and m["hand_contacts"] == 0)
    m["failure_reason"] = None if m["success"] else (takeback_failure_reason(
        released=t_release is not None, false_releases=m["false_releases"],
        dropped=m["dropped"], exit_delay_s=m["exit_delay_s"],
        hand_contacts=m["hand_contacts"],
        hand_contact_time_s=m.get("hand_contact_time_s"))
        or "failed")
    # The estimator against the truth while the robots hold: from 0.5 s
    # after t0 until the release (or the end).
    t0, t1 = sc.hold.switch_time_s + 0.5, (t_release or t[-1])
    m["estimator_error_N"] = tt.estimator_error(t, d["pad_support"][0],
                                                S_true, t0, t1)
    m["share_error"] = tt.estimator_error(t, d["share"][0], robot_share,
                                          t0, t1)
    m["observer_share_error"] = tt.estimator_error(
        t, d["share_observer"][0], robot_share, t0, t1)
    m["mocap_share_error"] = tt.estimator_error(
        t, d["share_mocap"][0], robot_share, t0, t1)
    m.update({
        "release_rule": tb.release_rule, "hesitating": path.hesitating,
        "release_time_s": t_release, "exit_time_s": t_exit,
        "grip_time_s": t_engaged, "lift_start_s": path.lift_start_s,
        "presenter_release_time_s": gt.first_time(
            t, d["presenter_released"][0] > 0.5),
        "transitions": parts.selector.transitions(
            parts.selector.GetMyContextFromRoot(context)),
        "sim_time_s": float(sim_s), "wall_time_s": float(wall_s),
        "real_time_factor": sim_s / wall_s if wall_s > 0 else None})
    series = {"t": t, "box_xyz": box, "pads": d["pad_positions"],
              "hand": d["hand"], "share": d["share"][0],
              "share_observer": d["share_observer"][0],
              "share_mocap": d["share_mocap"][0],
              "robot_share_true": robot_share,
              "support_probability": d["support_probability"][0],
              "pad_probabilities": d["pad_probabilities"],
              "mode": d["mode"][0], "phase": d["phase"][0],
              "touching": touch.all(axis=1), "t_release": t_release,
              "t_exit": t_exit, "t_carry": m["person_carries_time_s"],
              "t_lost": m["pads_lost_time_s"], "fraction": tb.fraction,
              "entry_threshold": tb.entry_threshold,
              "exit_threshold": tb.exit_threshold}
    return m, series

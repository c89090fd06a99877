"""The hand-over's metrics and series from its logs and the ground
truth (the vocabulary of scene/truth.py): `compute_metrics`.

Layer: jobs (the hand-over job's own; reads its parts, never another job).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drake_handover.control.carried_load import G
from drake_handover.scene import truth as gt
from drake_handover.scene.outcome import RunFacts, failure_reason
from drake_handover.systems.projected_inverse_dynamics import QP_STATUS

if TYPE_CHECKING:
    from drake_handover.jobs.handover import HandoverParts


def _transitions(parts: HandoverParts, context, t, mode) -> list:
    """The selector's transitions: its own log, or (a selector of the
    user's, without one) the changes of the logged mode, at the log's
    sample times."""
    if hasattr(parts.selector, "transitions"):
        return parts.selector.transitions(
            parts.selector.GetMyContextFromRoot(context))
    mode = np.rint(np.asarray(mode)).astype(int)
    changes = np.nonzero(np.diff(mode, prepend=0))[0]
    return [{"time_s": float(t[k]), "from": int(1 - mode[k]),
             "to": int(mode[k])} for k in changes]

def compute_metrics(parts: HandoverParts, context, wall_s: float,
                    sim_s: float):
    """metrics (dict) and series (dict of arrays) of a (partial) run."""
    sc = parts.scenario
    logs = {k: v.FindLog(context) for k, v in parts.logs.items()}
    t = logs["robot"].sample_times()
    data = {k: v.data() for k, v in logs.items()}
    robot, box = data["robot"], data["box"]
    geometry = gt.true_geometry(sc, robot, box)
    touch = gt.touching(data["true_wrenches"], sc.metrics.touch_force_n)
    gap = gt.gaps(geometry, touch)
    both = touch.all(axis=1)
    t_touch = gt.first_time(t, both)

    transitions = _transitions(parts, context, t, data["mode"][0])
    entries = [tr for tr in transitions if tr["to"] == 1]
    t_switch = entries[0]["time_s"] if entries else None
    delay = (t_switch - t_touch if (t_switch is not None and
                                    t_touch is not None) else None)

    sup_ctx = parts.supervisor.GetMyContextFromRoot(context)
    t_close = parts.supervisor.close_time(sup_ctx)
    t_release_robot = parts.supervisor.release_time(sup_ctx)
    t_release = gt.first_time(t, data["released"][0] > 0.5)
    p = parts.supervisor.params
    robot_release = None if math.isnan(t_release_robot) else t_release_robot
    false_in = gt.false_entries(t, transitions, gap, sc.metrics.false_gap_m)
    false_out = gt.false_exits(t, transitions, touch, robot_release,
                               slack=p.period)
    t_reentry = parts.supervisor.reentry_time(sup_ctx)
    t_place_end = (None if t_switch is None else t_switch + p.carry_delay_s
                   + parts.supervisor.carry_shift(sup_ctx)
                   + p.carry_duration_s + p.lower_duration_s)
    if t_place_end is not None and not math.isnan(t_reentry):
        # A re-grasp blends back into the timeline (phases module doc).
        t_place_end = max(t_place_end, t_reentry + p.regrasp_blend_s)
    # Slip (both pads), from just after the person lets go to the end of
    # the lowering; dropped: it exceeds the limit in that window.
    slip_m, dropped, t_drop = None, False, None
    if t_release is not None and t_place_end is not None:
        t_ref = t_release + sc.metrics.slip_reference_delay_s
        slip = gt.slip_series(t, geometry.box_in_pads, t_ref)
        slip_m = gt.window_max(t, slip, t_ref, t_place_end)
        held = (t >= t_ref) & (t <= t_place_end)
        dropped = gt.dropped(slip, held, sc.metrics.drop_slip_m)
        t_drop = gt.first_time(t, held & (slip > sc.metrics.drop_slip_m))
    # The box must end resting on the table (not on the floor, not in a hand).
    final = box[4:7, -1]
    on_table = gt.on_table(final, parts.z_rest, sc.metrics.rest_tolerance_m)
    if t_release is not None and not on_table:
        dropped = True
    place_error = gt.place_error(final, sc.world.place_target_xy)
    qp = data["qp_status"][:, -1]
    before = t < t_switch if t_switch is not None else np.ones(len(t), bool)
    # The robots against the person's hands (HandoverSim: any contact fails).
    hands = gt.hand_contacts(logs["hand_clearance"].sample_times(),
                             data["hand_clearance"][0])
    reason = failure_reason(RunFacts(
        switched=bool(entries),
        out_of_reach=bool(data["out_of_reach"][0, -1] > 0.5),
        close_started=not math.isnan(t_close),
        closest_gap_m=(float(np.min(np.max(gap[before], axis=1)))
                       if before.any() else None),
        max_probability=(float(np.max(data["probability"][0][before]))
                         if before.any() else None),
        entry_threshold=(sc.rule.entry_threshold
                         if sc.rule.selector == "confidence" else None),
        hand_contacts=hands["hand_contacts"],
        hand_contact_time_s=hands["hand_contact_time_s"],
        person_released=t_release is not None,
        measured_load_n=(G * float(data["carried_load"][0, -1])
                         if "carried_load" in data else None),
        weight_n=G * sc.world.box_mass,
        dropped=dropped, drop_time_s=t_drop, on_table=on_table,
        place_error_m=place_error,
        place_tolerance_m=sc.metrics.place_tolerance_m))
    success = reason is None
    metrics = {
        "success": success,
        "failure_reason": reason,
        "rule": sc.rule.name,
        "transition_count": len(entries),
        "exit_count": sum(1 for tr in transitions if tr["to"] == 0),
        "false_entries": len(false_in),
        "false_exits": len(false_out),
        "false_transitions": len(false_in) + len(false_out),
        "detection_delay_s": delay,
        "slip_m": slip_m,
        "place_error_m": place_error,
        "dropped": dropped,
        "qp_failures": int(qp[QP_STATUS["failures"]]),
        **hands,
        "real_time_factor": sim_s / wall_s if wall_s > 0 else None,
        "switch_time_s": t_switch,
        "true_touch_time_s": t_touch,
        "close_start_time_s": None if math.isnan(t_close) else t_close,
        "person_release_time_s": t_release,
        "robot_release_time_s": robot_release,
        "last_reentry_time_s": (None if math.isnan(t_reentry)
                                else t_reentry),
        "gap_at_switch_m": (None if t_switch is None else gap[max(0, int(
            np.searchsorted(t, t_switch, side="right")) - 1)].tolist()),
        "false_transition_details": false_in,
        "false_exit_details": false_out,
        "box_final_xyz": final.tolist(),
        "qp_saturated_steps": int(qp[QP_STATUS["saturated_steps"]]),
        **carried_load_metrics(parts, sup_ctx, data),
        "delta_m": float(sc.confidence.delta),
        # The window in use (evidence_ratio may lengthen confidence.window,
        # the minimum, at this noise: chains/switching.confidence_params).
        "window": int(parts.estimator.params.window),
        "window_min": int(sc.confidence.window),
        "sim_time_s": float(sim_s),
        "wall_time_s": float(wall_s),
    }
    series = {"t": t, "box_xyz": box[4:7], "pads": geometry.pads,
              "grabs": geometry.grabs, "mocap_grabs": data["grab_points"],
              "gap": gap, "probability": data["probability"][0],
              "mode": data["mode"][0], "phase": data["phase"][0],
              "touching": both,
              "measured_distance": data["measured_distance"][0],
              "intercept": data["intercept"],
              "t_switch": t_switch, "t_touch": t_touch,
              "t_release": t_release}
    return metrics, series

def carried_load_metrics(parts: HandoverParts, sup_ctx, data) -> dict:
    """With grasp.estimate_mass: the mass the controller measured and held
    for the carry (kg, the last sample with the load carried; None if
    never) and when the supervisor saw the load carried (s, None if
    never); else {}."""
    if "carried_load" not in data:
        return {}
    est = data["carried_load"]
    held = np.flatnonzero(est[4] > 0.5)
    t_carried = parts.supervisor.carried_time(sup_ctx)
    return {"measured_mass_kg": (float(est[0, held[-1]]) if held.size
                                 else None),
            "load_carried_time_s": (None if math.isnan(t_carried)
                                    else t_carried)}

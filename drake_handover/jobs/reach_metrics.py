"""The reach job's metrics from its samples: `compute_metrics`.

Layer: jobs (the reach job's own; reads its parts, never another job).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from drake_handover.scenario import Scenario

if TYPE_CHECKING:
    from drake_handover.jobs.reach import Reach, _Samples

# Arrival at standoff: within ARRIVAL_TOL of the standoff point, m ...
ARRIVAL_TOL = 0.01
# ... and staying within STAY_TOL of it from then on, m.
STAY_TOL = 0.02


def _first_entry(t, err, tol=ARRIVAL_TOL):
    """The first time err is within tol (NaN if never)."""
    inside = np.nonzero(err <= tol)[0]
    return float(t[inside[0]]) if inside.size else float("nan")

def _arrival_time(t, err, tol=ARRIVAL_TOL, stay=STAY_TOL):
    """Arrival at standoff: the first time err is within tol AFTER WHICH it
    never leaves the band `stay` again (NaN if never).  A pad that sweeps
    through its grab point and falls behind again (a fly-by) has not
    arrived; `_first_entry` reports the first touch of the 1 cm ball."""
    outside = np.nonzero(err > stay)[0]
    start = outside[-1] + 1 if outside.size else 0
    inside = np.nonzero(err[start:] <= tol)[0]
    return float(t[start + inside[0]]) if inside.size else float("nan")

def compute_metrics(reach: Reach, samples: _Samples, record,
                    scenario: Scenario) -> dict:
    context = record.context
    box_stop = samples.box_stop
    t = np.array(samples.ts)
    errs = np.array(samples.errs)
    dists = np.array(samples.dists)
    arrival = [_arrival_time(t, errs[:, i]) for i in range(2)]
    first = [_first_entry(t, errs[:, i]) for i in range(2)]
    both = max(arrival) if not np.isnan(arrival).any() else float("nan")
    # Tracking: after both pads have arrived AND the approach is over (the
    # box only sways in the person's hand).
    after = (t >= max(both, box_stop)) if not math.isnan(both) else \
        np.zeros_like(t, bool)
    # After arrival: from both pads' arrival to the end of the run.
    settled = (t >= both) if not math.isnan(both) else np.zeros_like(t, bool)
    # Overshoot: the worst error from the FIRST entry into the 1 cm ball to
    # the end of the approach (a fly-by shows here).
    first_both = max(first) if not np.isnan(first).any() else float("nan")
    settle = (t >= first_both) & (t <= box_stop) \
        if not math.isnan(first_both) else np.zeros_like(t, bool)
    sat = reach.saturation_log.FindLog(context).data()[0]
    wall, sim = record.wall_s, record.sim_s
    return {
        "arrival_time_gap_s": abs(arrival[0] - arrival[1]),
        "max_tracking_error_m": float(errs[after].max()) if after.any()
        else float("nan"),
        "min_arm_arm_distance_m": float(dists.min()),
        "max_joint_limit_violation_rad": float(max(samples.viol)),
        "saturated_steps": int(np.count_nonzero(sat > 0)),
        "max_error_after_arrival_m": float(errs[settled].max())
        if settled.any() else float("nan"),
        "max_overshoot_m": float(errs[settle].max())
        if settle.any() else float("nan"),
        "arrival_time_left_s": arrival[0],
        "arrival_time_right_s": arrival[1],
        "first_entry_left_s": first[0],
        "first_entry_right_s": first[1],
        "arrival_tolerance_m": ARRIVAL_TOL,
        "stay_tolerance_m": STAY_TOL,
        "box_stop_time_s": box_stop,
        "arrived_before_box_stopped": bool(both < box_stop),
        "final_pad_error_m": errs[-1].tolist(),
        "safety_distance_m": float(scenario.ik.safety_distance),
        "final_gamma": float(samples.gammas[-1]),
        "sim_time_s": sim,
        "wall_time_s": wall,
        "real_time_factor": sim / wall if wall > 0 else None,
    }

"""Why a run failed: one sentence from the facts its metrics already hold.

`failure_reason(facts)` returns None for a success, else the first failure
along the hand-over's order of events (the earliest failure explains the
rest: a box never reached is also never placed):

  1. never switched: the person let go first (the box fell) / the box
     stopped out of reach / the pads never closed onto it / the
     confidence stayed below delta_p;
  2. the robot touched the person's hand;
  3. the person never let go;
  4. dropped (with the time);
  5. not on the table, or placed outside the tolerance.

The Monte Carlo tables count runs by `failure_kind(reason)`: the reason
without its parenthesised details and times, so that numbers do not split
the count.

Layer: numerics (plain Python).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional


@dataclass(frozen=True)
class RunFacts:
    """What a hand-over's metrics know (None where it never happened)."""
    switched: bool
    out_of_reach: bool = False
    close_started: bool = True
    # The pads' closest approach to their faces before any switch, m.
    closest_gap_m: Optional[float] = None
    # The largest contact probability before the first switch.
    max_probability: Optional[float] = None
    entry_threshold: Optional[float] = None
    hand_contacts: int = 0
    hand_contact_time_s: Optional[float] = None
    person_released: bool = True
    # When the person let go (None: never).
    person_release_time_s: Optional[float] = None
    # The load the arms measured when the person should have let go, N,
    # and the share of the weight the person's release needs, N.
    measured_load_n: Optional[float] = None
    weight_n: Optional[float] = None
    dropped: bool = False
    drop_time_s: Optional[float] = None
    on_table: bool = True
    place_error_m: float = 0.0
    place_tolerance_m: float = math.inf


def failure_reason(f: RunFacts) -> Optional[str]:
    """None for a success; else why the run failed (module doc)."""
    if not f.switched:
        if f.person_release_time_s is not None:
            return (f"never switched: the person let go at "
                    f"{f.person_release_time_s:.2f} s, before the arms held "
                    "the box")
        if f.out_of_reach:
            return ("never switched: the box stopped out of reach of both "
                    "arms (they waited at their start posture)")
        if not f.close_started:
            closest = ("" if f.closest_gap_m is None else
                       f" (closest {1e3 * f.closest_gap_m:.0f} mm)")
            return ("never switched: the pads never closed onto the box"
                    + closest)
        p = ("" if f.max_probability is None else
             f" (max P = {f.max_probability:.3g}")
        if p and f.entry_threshold is not None:
            p += f", delta_p = {f.entry_threshold:g}"
        return ("never switched: confidence stayed below delta_p"
                + (p + ")" if p else ""))
    if f.hand_contacts:
        when = ("" if f.hand_contact_time_s is None
                else f" at {f.hand_contact_time_s:.2f} s")
        return "touched the person's hand" + when
    if not f.person_released:
        load = ""
        if f.measured_load_n is not None and f.weight_n is not None:
            load = (f" (the arms carried {f.measured_load_n:.0f} N of the "
                    f"box's {f.weight_n:.0f} N)")
        return "the person never let go" + load
    if f.dropped:
        when = "" if f.drop_time_s is None else f" at {f.drop_time_s:.2f} s"
        return "dropped" + when
    if not f.on_table:
        return "the box did not end resting on the table"
    if not f.place_error_m < f.place_tolerance_m:
        return (f"placed {1e3 * f.place_error_m:.0f} mm from the target "
                f"(tolerance {1e3 * f.place_tolerance_m:.0f} mm)")
    return None


def takeback_failure_reason(released: bool, false_releases: int,
                            dropped: bool, exit_delay_s: Optional[float],
                            hand_contacts: int = 0,
                            hand_contact_time_s: Optional[float] = None
                            ) -> Optional[str]:
    """None for a successful take-back; else why it failed, first failure
    first (takeback_truth.takeback_metrics's success, in words)."""
    if hand_contacts:
        when = ("" if hand_contact_time_s is None
                else f" at {hand_contact_time_s:.2f} s")
        return "touched the person's hand" + when
    if false_releases:
        return "let go while the person did not hold the box"
    if dropped:
        return "dropped"
    if not released:
        return "never let go: the release criterion was never met"
    if exit_delay_s is None:
        return "never left contact after the release"
    if exit_delay_s < 0.0:
        return "left contact before the pads opened"
    return None


def failure_kind(reason: Optional[str]) -> str:
    """The reason without its numbers, for counting runs ("success" for
    None)."""
    if reason is None:
        return "success"
    kind = re.sub(r"\s*\([^)]*\)", "", reason)
    kind = re.sub(r" at -?[\d.]+ s\b", "", kind)
    return re.sub(r"\d+(\.\d+)?", "N", kind).strip()

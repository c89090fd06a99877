"""The hand-over phase logic's parameters (`PhaseParams`) and their one
translation from the scenario (`PhaseParams.from_scenario`): every field
named as one of handover:'s is that field.

Layer: numerics (the scenario read by name; no Drake).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from drake_handover.planning.trajectories import ObjectTimeline


# The decision value the distance baselines read as "far": the release.
FAR_DECISION = 1.0e3


def lift_steps_max(scenario) -> int:
    """The lift's steps at most: handover.lift_max_m over lift_m with
    grasp.estimate_mass (the lift until the load is carried), else 1."""
    h = scenario.handover
    if (not scenario.grasp.estimate_mass or h.lift_max_m is None
            or h.lift_m <= 0.0):
        return 1
    return max(1, int(math.floor(h.lift_max_m / h.lift_m + 1e-9)))


def release_value_for(selector: str) -> float:
    """The decision value that means "free" for a selector rule: P = 0 for
    "confidence", FAR_DECISION (a distance, m) for the distance baselines."""
    return 0.0 if selector == "confidence" else FAR_DECISION


@dataclass(frozen=True)
class PhaseParams:
    """The supervisor's numbers (from scenario.handover/planner/world)."""
    standoff: float
    close_tolerance_m: float
    close_max_speed: float
    align_tolerance_m: float
    align_timeout_s: float
    close_dwell_s: float
    close_duration_s: float
    squeeze_m: float
    lift_m: float
    lift_delay_s: float
    lift_duration_s: float
    carry_delay_s: float
    carry_duration_s: float
    lower_duration_s: float
    settle_s: float
    place_xy: tuple
    # Desired object height at the end of the lowering (rest - press), m.
    place_z: float
    retreat_opening_m: float
    retreat_lift_m: float
    retreat_duration_s: float
    # The decision value that means "free" for the selector in use.
    release_value: float = 0.0
    period: float = 0.001
    # The safe exit: the box is between the latched pads while both grab
    # points are within `regrasp_tolerance_m` of them along their normals
    # and `regrasp_tangential_m` across, m; the re-entry's blend into the
    # object timeline, s.
    regrasp_tolerance_m: float = 0.02
    regrasp_tangential_m: float = 0.05
    regrasp_blend_s: float = 0.5
    # The re-closing: this far inside the faces (m; u2's joint impedance
    # must squeeze the box's weight by friction), minimum-jerk over this
    # long (s; the box is falling).
    regrasp_squeeze_m: float = 0.01
    regrasp_close_s: float = 0.05
    # Each pad's reference offset (world, m) that makes u2's joint
    # impedance exert the re-grasp's holding force: C_i f_i, C_i its
    # compliance at the pad, f_i the squeeze along the normal plus half
    # the box's weight (`chains.free_space.regrasp_offsets`); 0: none.
    regrasp_offsets: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    # The lift until the load is carried (`lift_plan`): with `carry_gate`
    # the carry waits for the load to be measured carried, and the lift
    # goes on meanwhile, at most this many steps of `lift_m`; without it,
    # one step and the carry on its clock.
    carry_gate: bool = False
    lift_steps_max: int = 1

    @classmethod
    def from_scenario(cls, scenario, z_rest: float) -> "PhaseParams":
        """The phase logic's numbers from a Scenario: every field named as
        one of `scenario.handover`'s is that field; the others are the
        planner's standoff, the IK's period, the place target
        (world.place_target_xy, z_rest - handover.place_press_m), the
        selector's "free" value, grasp.estimate_mass (the carry gate) and
        `lift_steps_max`; z_rest the box's height at rest on the table."""
        h = scenario.handover
        given = dict(
            standoff=scenario.planner.standoff,
            place_xy=tuple(scenario.world.place_target_xy),
            place_z=z_rest - h.place_press_m,
            release_value=release_value_for(scenario.rule.selector),
            period=scenario.ik.period_s,
            carry_gate=scenario.grasp.estimate_mass,
            lift_steps_max=lift_steps_max(scenario))
        named = {f.name: getattr(h, f.name) for f in dataclasses.fields(cls)
                 if f.name not in given and hasattr(h, f.name)}
        return cls(**given, **named)

    @property
    def release_delay_s(self) -> float:
        """From the switch to the commanded release (plus `lift_plan`'s
        shift)."""
        return (self.carry_delay_s + self.carry_duration_s
                + self.lower_duration_s + self.settle_s)

    def lift_plan(self, t_carried: float) -> tuple[int, float]:
        """(lift steps, shift of the carry and all after it, s) for a load
        measured carried `t_carried` s after the switch (NaN: not yet).
        The lift rises in steps of `lift_m` (each minimum-jerk over
        `lift_duration_s`, back to back) while the load is not measured
        carried, at most `lift_steps_max`; the step in progress when it is
        carried is finished.  The carry starts at `carry_delay_s`, or at
        the end of the last step or at t_carried if later; not yet carried:
        all the steps and no carry (shift inf).  Without `carry_gate`: (1,
        0)."""
        if not self.carry_gate:
            return 1, 0.0
        if math.isnan(t_carried):
            return self.lift_steps_max, math.inf
        steps = min(max(int(math.floor(
            (t_carried - self.lift_delay_s) / self.lift_duration_s)) + 1, 1),
            self.lift_steps_max)
        lift_end = self.lift_delay_s + steps * self.lift_duration_s
        return steps, max(0.0, lift_end - self.carry_delay_s,
                          t_carried - self.carry_delay_s)

    def object_timeline(self, p0, steps: int = 1,
                        shift: float = 0.0) -> ObjectTimeline:
        """The contact phase's timeline from the pads' midpoint p0 at the
        switch, on the clock of the time since the switch: `steps` lift
        steps, the carry `shift` s after `carry_delay_s` (`lift_plan`)."""
        return ObjectTimeline(
            start=np.asarray(p0, float), lift=self.lift_m,
            place_xy=tuple(self.place_xy), place_z=self.place_z,
            lift_start_s=self.lift_delay_s,
            lift_duration_s=self.lift_duration_s,
            carry_start_s=self.carry_delay_s + shift,
            carry_duration_s=self.carry_duration_s,
            lower_duration_s=self.lower_duration_s, lift_steps=steps)

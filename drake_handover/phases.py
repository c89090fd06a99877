"""The hand-over's phases around the hybrid switch of eq. (9): pure numpy.

The paper switches u2 (free space) to u1 (contact) when the confidence of
contact exceeds delta_p; how u2 reaches the contact and what follows the
hand-over are ours (the LeafSystem is `systems/phase_supervisor.py`):

  APPROACH  u2 tracks the planner's pad references (`standoff` outside the
            grab faces);
  CLOSING   once both pads are within `standoff + close_tolerance` (m) of
            their grab points, the box is slower than `close_max_speed`
            (m/s), and both pads' offsets from their grab points across the
            pad normals are below `align_tolerance` (m) -- or have been near
            and slow for `align_timeout_s` -- for `close_dwell_s`: the
            references move along the desired pad normals from the standoff
            to `squeeze` (m) inside the faces, minimum-jerk over
            `close_duration_s` (`pad_references`);
  CONTACT   from the selector's first switch: the desired object trajectory
            of eq. (26) (`object_reference`: hold, lift, carry, lower, the
            one `trajectories.ObjectTimeline`); u2's references follow the
            measured pads;
  RETREAT   `release_delay_s` after the switch, or as soon as the selector
            leaves contact once the lowering is done: the decision passed to
            the selector is overridden by `release_value` (P := 0 for the
            confidence rule, a far distance for the baselines,
            `release_value_for`), and u2's references open each pad by
            `retreat_opening` along its normal and lift it by
            `retreat_lift` (m) over `retreat_duration_s`.

`step(state, inputs, params) -> state` is the transition at one tick.
Times in s, positions in m, world frame; pads as (2, 3) rows (left, right).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numpy as np

from drake_handover.trajectories import (ObjectTimeline, min_jerk,
                                         object_trajectory)

# The decision value the distance baselines read as "far": the release.
FAR_DECISION = 1.0e3


class Phase(enum.IntEnum):
    APPROACH = 0
    CLOSING = 1
    CONTACT = 2
    RETREAT = 3


def release_value_for(selector: str) -> float:
    """The decision value that means "free" for a selector rule: P = 0 for
    "confidence", FAR_DECISION (a distance, m) for the distance baselines."""
    return 0.0 if selector == "confidence" else FAR_DECISION


@dataclass(frozen=True)
class PhaseParams:
    """The supervisor's numbers (from scenario.handover/planner/world)."""
    standoff: float
    close_tolerance: float
    close_max_speed: float
    align_tolerance: float
    align_timeout_s: float
    close_dwell_s: float
    close_duration_s: float
    squeeze: float
    lift: float
    lift_delay_s: float
    lift_duration_s: float
    carry_delay_s: float
    carry_duration_s: float
    lower_duration_s: float
    settle_s: float
    place_xy: tuple
    # Desired object height at the end of the lowering (rest - press), m.
    place_z: float
    retreat_opening: float
    retreat_lift: float
    retreat_duration_s: float
    # The decision value that means "free" for the selector in use.
    release_value: float = 0.0
    period: float = 0.001

    @property
    def release_delay_s(self) -> float:
        """From the switch to the commanded release."""
        return (self.carry_delay_s + self.carry_duration_s
                + self.lower_duration_s + self.settle_s)

    def object_timeline(self, p0) -> ObjectTimeline:
        """The contact phase's timeline from the pads' midpoint p0 at the
        switch, on the clock of the time since the switch."""
        return ObjectTimeline(
            start=np.asarray(p0, float), lift=self.lift,
            place_xy=tuple(self.place_xy), place_z=self.place_z,
            lift_start_s=self.lift_delay_s,
            lift_duration_s=self.lift_duration_s,
            carry_start_s=self.carry_delay_s,
            carry_duration_s=self.carry_duration_s,
            lower_duration_s=self.lower_duration_s)


def _nan(*shape):
    return field(default_factory=lambda: np.full(shape, np.nan))


@dataclass(frozen=True, eq=False)
class SupervisorState:
    """What the supervisor remembers (NaN: not yet)."""
    phase: Phase = Phase.APPROACH
    # Since when both pads are near, the box slow and the pads aligned.
    t_near: float = math.nan
    # Since when both pads are near and the box slow (alignment timeout).
    t_slow: float = math.nan
    t_close: float = math.nan
    t_switch: float = math.nan
    t_release: float = math.nan
    # The pads' midpoint at the switch (3,).
    p0: np.ndarray = _nan(3)
    # The pads' positions and normals at the release (2, 3).
    pads_release: np.ndarray = _nan(2, 3)
    normals_release: np.ndarray = _nan(2, 3)


@dataclass(frozen=True, eq=False)
class SupervisorInputs:
    """One tick's inputs (pads, grab points, normals: (2, 3))."""
    t: float
    mode: bool                    # the selector is in contact
    pads: np.ndarray              # measured pad positions
    pad_normals: np.ndarray       # measured pad +z
    grabs: np.ndarray             # the mocap's grab points
    object_velocity: np.ndarray   # the planner's filtered box velocity (3,)
    mean_relative: np.ndarray     # the estimator's window-mean pads - grabs
    planner_normals: np.ndarray   # the planner's desired pad +z


def tangential_offsets(mean_relative, normals) -> np.ndarray:
    """(2, 3): the window-mean pad - grab point offsets across the normals."""
    m, n = np.asarray(mean_relative), np.asarray(normals)
    return m - np.sum(m * n, axis=1, keepdims=True) * n


def step(state: SupervisorState, u: SupervisorInputs,
         p: PhaseParams) -> SupervisorState:
    """The phase transition at one tick (see the module doc)."""
    t = u.t
    if state.phase in (Phase.APPROACH, Phase.CLOSING) and u.mode:
        return dataclasses.replace(state, phase=Phase.CONTACT, t_switch=t,
                                   p0=np.asarray(u.pads).mean(axis=0))
    if state.phase == Phase.APPROACH:
        return _approach(state, u, p)
    if state.phase == Phase.CONTACT:
        since = t - state.t_switch
        # The timed release, or the selector left contact by itself once
        # the box was lowered onto the target: release from where the pads
        # are, rather than let u2 chase the planner's references, which
        # follow the very box it would drag away.
        if (since >= p.release_delay_s - 1e-9
                or (not u.mode
                    and since >= p.release_delay_s - p.settle_s - 1e-9)):
            return dataclasses.replace(
                state, phase=Phase.RETREAT, t_release=t,
                pads_release=np.array(u.pads, float).reshape(2, 3),
                normals_release=np.array(u.pad_normals,
                                         float).reshape(2, 3))
    return state


def _approach(state: SupervisorState, u: SupervisorInputs,
              p: PhaseParams) -> SupervisorState:
    """The closing gate: near, slow, aligned (or timed out), for the dwell."""
    t = u.t
    speed = np.linalg.norm(u.object_velocity)
    near = bool(np.all(np.linalg.norm(np.asarray(u.pads) - u.grabs, axis=1)
                       <= p.standoff + p.close_tolerance))
    near = near and speed <= p.close_max_speed
    t_slow = state.t_slow
    if not near:
        t_slow = math.nan
    elif math.isnan(t_slow):
        t_slow = t
    aligned = bool(np.all(np.linalg.norm(
        tangential_offsets(u.mean_relative, u.planner_normals), axis=1)
        <= p.align_tolerance))
    near = near and (aligned or t - t_slow >= p.align_timeout_s - 1e-9)
    t_near = state.t_near
    if not near:
        t_near = math.nan
    elif math.isnan(t_near):
        t_near = t
    if near and t - t_near >= p.close_dwell_s - 1e-9:
        return dataclasses.replace(state, phase=Phase.CLOSING, t_close=t,
                                   t_near=t_near, t_slow=t_slow)
    return dataclasses.replace(state, t_near=t_near, t_slow=t_slow)


def closing_offset(t_close: float, t: float,
                   p: PhaseParams) -> tuple[float, float]:
    """(s, ds/dt): how far the references have moved from the standoff into
    the faces, m and m/s (0 before the closing)."""
    if math.isnan(t_close):
        return 0.0, 0.0
    s, ds, _ = min_jerk((t - t_close) / p.close_duration_s)
    depth = p.standoff + p.squeeze
    return depth * s, depth * ds / p.close_duration_s


def retreat_references(state: SupervisorState, t: float, p: PhaseParams):
    """(positions, velocities) (2, 3) of the opening and lifting pads."""
    s, ds, _ = min_jerk((t - state.t_release) / p.retreat_duration_s)
    up = np.array([0.0, 0.0, 1.0])
    move = np.array([-p.retreat_opening * n + p.retreat_lift * up
                     for n in state.normals_release])
    return (state.pads_release + s * move,
            (ds / p.retreat_duration_s) * move)


def pad_references(state: SupervisorState, t: float, mode: bool,
                   planner, pads, pad_normals, p: PhaseParams):
    """(positions, velocities, normals), each (2, 3), for the IK (u2).
    `planner`: the planner's (positions, velocities, normals) (2, 3)."""
    if state.phase == Phase.RETREAT:
        pos, vel = retreat_references(state, t, p)
        return pos, vel, state.normals_release
    if state.phase == Phase.CONTACT and mode:
        # u1 drives the arms; u2's references follow the measured pads.
        return (np.asarray(pads).reshape(2, 3), np.zeros((2, 3)),
                np.asarray(pad_normals).reshape(2, 3))
    plan_p, plan_v, normals = (np.asarray(a).reshape(2, 3) for a in planner)
    s, ds = closing_offset(state.t_close, t, p)
    return plan_p + s * normals, plan_v + ds * normals, normals


def object_reference(state: SupervisorState, t: float, pads,
                     p: PhaseParams) -> np.ndarray:
    """[p, v, a] (9) of the desired object centre (eq. 26's x_d): before
    the switch the pads' midpoint at rest, then the object timeline."""
    if math.isnan(state.t_switch):
        mid = np.asarray(pads).reshape(2, 3).mean(0)
        return np.concatenate([mid, np.zeros(6)])
    pos, vel, acc = object_trajectory(p.object_timeline(state.p0),
                                      t - state.t_switch)
    return np.concatenate([pos, vel, acc])


def decision_override(phase: Phase, decision: float,
                      p: PhaseParams) -> float:
    """The decision passed to the selector: `release_value` once released."""
    return p.release_value if phase == Phase.RETREAT else decision

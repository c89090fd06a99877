"""The hand-over's phases around the hybrid switch of eq. (9): pure numpy.

The paper switches u2 (free space) to u1 (contact) when the confidence of
contact exceeds delta_p; how u2 reaches the contact and what follows the
hand-over are ours (the LeafSystem is `systems/phase_supervisor.py`):

  APPROACH  u2 tracks the planner's pad references (`standoff` outside the
            grab faces);
  CLOSING   once both pads are within `standoff + close_tolerance` (m) of
            their grab points on the estimator's gated window means
            (`mean_relative`: each pad's last full window, NaN before the
            first; never a raw sample: `near_evidence`), the box is
            slower than `close_max_speed`
            (m/s), and both pads' offsets from their grab points across the
            pad normals are below `align_tolerance_m` (m) -- or have been near
            and slow for `align_timeout_s` -- for `close_dwell_s`: the
            references move along the desired pad normals from the standoff
            to `squeeze_m` (m) inside the faces, minimum-jerk over
            `close_duration_s` (`pad_references`);
  CONTACT   from the selector's first switch: the desired object trajectory
            of eq. (26) (`object_reference`: hold, lift, carry, lower, the
            one `trajectories.ObjectTimeline` on the clock of the time since
            the first switch); while the selector is in contact, u2's
            references follow the measured pads;
  RETREAT   the commanded release: `release_delay_s` after the switch while
            the selector is in contact, or as soon as the selector leaves
            contact once the lowering is done (the box is on the table): the
            decision passed to the selector is overridden by
            `release_value` (P := 0 for the confidence rule, a far distance
            for the baselines, `release_value_for`), and u2's references
            open each pad by `retreat_opening_m` along its normal and lift it
            by `retreat_lift_m` (m) over `retreat_duration_s`.

The safe exit (an exit of the selector from contact in CONTACT, before the
lowering is done, or while still out of contact at the timed release): the
pads never open. At the exit (`t_exit`) u2's references latch the measured
pads and their normals and hold them (they do not chase the planner, whose
references follow the box at the standoff). While the mocap's grab points (held
at their last sample when occluded) are within `regrasp_tolerance_m` (m) of
both latched pads along their normals and `regrasp_tangential_m` (m) across
them (checked from the exit's own tick on), the box is still between them
(`box_between`): the references re-close from the latched pads along the
latched normals by the normal gap then measured (clipped to [0, standoff +
close_tolerance]) plus `regrasp_squeeze_m`, and by `regrasp_offsets` (where
u2's joint impedance exerts the holding force: its compliance times the
squeeze and half the box's weight), minimum-jerk over
`regrasp_close_s` (`t_reclose`; once started it is kept): quicker and
deeper than the first closing, because the person no longer holds the box
and u2's joint impedance must squeeze its weight by friction. A box that
left the pads leaves them holding. While out of contact the object
reference is the pads' midpoint at rest, so the contact controller (which
re-latches its references every free tick) is ready. When the selector
re-enters contact (`t_reentry`, midpoint `p_reentry`), the object timeline
continues on its clock, blended from the box where it is: x_d = p_re + s
(x_tl(t) - p_re), s = min_jerk((t - t_reentry) / `regrasp_blend_s`), so p,
v and a of x_d are continuous at the re-entry (`object_reference`). The
timed release waits for the contact: a box held by u2 after a lost contact
is never let go.

`step(state, inputs, params) -> state` is the transition at one tick; it
returns `state` itself when nothing changed.
Times in s, positions in m, world frame; pads as (2, 3) rows (left, right).
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numpy as np

from drake_handover.planning.trajectories import (ObjectTimeline, min_jerk,
                                         object_state, object_trajectory)

# The decision value the distance baselines read as "far": the release.
FAR_DECISION = 1.0e3


class Phase(enum.IntEnum):
    APPROACH = 0
    CLOSING = 1
    CONTACT = 2
    RETREAT = 3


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
    # The safe exit (module doc): since when the selector is out of
    # contact in CONTACT, the pads and normals latched then (2, 3), since
    # when they re-close and by how much along each normal (2,).
    t_exit: float = math.nan
    pads_exit: np.ndarray = _nan(2, 3)
    normals_exit: np.ndarray = _nan(2, 3)
    t_reclose: float = math.nan
    reclose_depth: np.ndarray = _nan(2)
    # The last re-entry into contact and the pads' midpoint then (3,).
    t_reentry: float = math.nan
    p_reentry: np.ndarray = _nan(3)
    # When the load was first measured carried in CONTACT (`lift_plan`).
    t_carried: float = math.nan


@dataclass(frozen=True, eq=False)
class SupervisorInputs:
    """One tick's inputs (pads, grab points, normals: (2, 3))."""
    t: float
    mode: bool                    # the selector is in contact
    pads: np.ndarray              # measured pad positions
    pad_normals: np.ndarray       # measured pad +z
    grabs: np.ndarray             # the mocap's grab points
    object_velocity: np.ndarray   # the planner's filtered box velocity (3,)
    mean_relative: np.ndarray     # the estimator's gated window-mean pads -
    #                               grabs (NaN rows: no full window yet)
    planner_normals: np.ndarray   # the planner's desired pad +z
    load_carried: bool = True     # the robots carry the box alone (measured)


def tangential_offsets(mean_relative, normals) -> np.ndarray:
    """(2, 3): the window-mean pad - grab point offsets across the normals."""
    m, n = np.asarray(mean_relative), np.asarray(normals)
    return m - np.sum(m * n, axis=1, keepdims=True) * n


def _floats(a, n: int) -> list:
    """An array of n numbers as a list of Python floats (the closing gate
    runs every supervisor tick of the approach: no numpy on 3-vectors)."""
    return np.asarray(a, float).reshape(n).tolist()


def _norm3(v, i: int = 0) -> float:
    """||v[i:i + 3]|| of a list of floats (NaN stays NaN)."""
    return math.sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2])


def tangential_norms(mean_relative, normals) -> tuple:
    """The two norms of `tangential_offsets`, on Python floats."""
    m, n = _floats(mean_relative, 6), _floats(normals, 6)
    out = [0.0, 0.0]
    for j, i in enumerate((0, 3)):
        d = m[i] * n[i] + m[i + 1] * n[i + 1] + m[i + 2] * n[i + 2]
        out[j] = _norm3((m[i] - d * n[i], m[i + 1] - d * n[i + 1],
                         m[i + 2] - d * n[i + 2]))
    return tuple(out)


def near_evidence(mean_relative, p: PhaseParams) -> bool:
    """Both pads are near their grab points on the estimator's gated window
    means (NaN, no full window yet, is not near): never on one raw mocap
    sample, which a single wrong sample would make far (or near)."""
    m = _floats(mean_relative, 6)
    limit = p.standoff + p.close_tolerance_m
    return _norm3(m, 0) <= limit and _norm3(m, 3) <= limit


def step(state: SupervisorState, u: SupervisorInputs,
         p: PhaseParams) -> SupervisorState:
    """The phase transition at one tick (see the module doc)."""
    t = u.t
    if state.phase in (Phase.APPROACH, Phase.CLOSING) and u.mode:
        return dataclasses.replace(
            state, phase=Phase.CONTACT, t_switch=t,
            p0=np.asarray(u.pads).mean(axis=0),
            t_carried=t if u.load_carried else math.nan)
    if state.phase == Phase.APPROACH:
        return _approach(state, u, p)
    if state.phase == Phase.CONTACT:
        return _contact(state, u, p)
    return state


def carry_shift(state: SupervisorState, p: PhaseParams) -> float:
    """How much later than `carry_delay_s` the carry starts, s
    (`PhaseParams.lift_plan`; inf: the load is not carried yet)."""
    return p.lift_plan(state.t_carried - state.t_switch)[1]


def contact_timeline(state: SupervisorState,
                     p: PhaseParams) -> ObjectTimeline:
    """The object timeline of the contact phase in `state`."""
    steps, shift = p.lift_plan(state.t_carried - state.t_switch)
    return p.object_timeline(state.p0, steps, shift)


def lowered(state: SupervisorState, t: float, p: PhaseParams) -> bool:
    """The object reference has reached the end of the lowering: on the
    timeline's clock, and, after a re-entry that came later, at the end of
    its blend."""
    t_low = (state.t_switch + carry_shift(state, p) + p.release_delay_s
             - p.settle_s)
    if t < t_low - 1e-9:
        return False
    return (math.isnan(state.t_reentry) or state.t_reentry <= t_low
            or t >= state.t_reentry + p.regrasp_blend_s - 1e-9)


def box_between(pads_exit, normals_exit, grabs, p: PhaseParams) -> bool:
    """The box is still between the latched pads: for both pads, the grab
    point (finite) is within `regrasp_tolerance_m` of the pad along its
    normal and within `regrasp_tangential_m` across it (the pad is still on
    its face, even if the box slid along it)."""
    g = np.asarray(grabs, float).reshape(2, 3)
    if not np.all(np.isfinite(g)):
        return False
    rel = g - pads_exit
    normal = np.sum(rel * normals_exit, axis=1)
    across = np.linalg.norm(rel - normal[:, None] * normals_exit, axis=1)
    return bool(np.all(np.abs(normal) <= p.regrasp_tolerance_m)
                and np.all(across <= p.regrasp_tangential_m))


def reclose_depth(pads_exit, normals_exit, grabs, p: PhaseParams):
    """(2,): how far each pad re-closes along its normal: its normal gap
    to the grab point, clipped to [0, standoff + close_tolerance], plus
    `regrasp_squeeze_m`."""
    gap = np.sum((np.asarray(grabs, float).reshape(2, 3) - pads_exit)
                 * normals_exit, axis=1)
    return np.clip(gap, 0.0, p.standoff + p.close_tolerance_m) + \
        p.regrasp_squeeze_m


def _release(state: SupervisorState, u: SupervisorInputs):
    return dataclasses.replace(
        state, phase=Phase.RETREAT, t_release=u.t,
        pads_release=np.array(u.pads, float).reshape(2, 3),
        normals_release=np.array(u.pad_normals, float).reshape(2, 3))


def _contact(state: SupervisorState, u: SupervisorInputs,
             p: PhaseParams) -> SupervisorState:
    """CONTACT: the timed release, the release on an exit once lowered,
    and the safe exit (module doc); the load's carry gate."""
    t = u.t
    if math.isnan(state.t_carried) and u.load_carried:
        state = dataclasses.replace(state, t_carried=t)
    exited = not math.isnan(state.t_exit)
    if u.mode:
        if exited:
            return dataclasses.replace(
                state, t_exit=math.nan, t_reclose=math.nan, t_reentry=t,
                p_reentry=np.asarray(u.pads, float).reshape(2, 3).mean(0))
        blended = (math.isnan(state.t_reentry) or t >= state.t_reentry
                   + p.regrasp_blend_s + p.settle_s - 1e-9)
        if t - state.t_switch >= (p.release_delay_s + carry_shift(state, p)
                                  - 1e-9) and blended:
            return _release(state, u)
        return state
    if not exited:
        # The selector left contact once the box was lowered onto the
        # target: release from where the pads are.  Before: hold them.
        if lowered(state, t, p):
            return _release(state, u)
        state = dataclasses.replace(
            state, t_exit=t,
            pads_exit=np.array(u.pads, float).reshape(2, 3),
            normals_exit=np.array(u.pad_normals, float).reshape(2, 3))
    if math.isnan(state.t_reclose) and box_between(
            state.pads_exit, state.normals_exit, u.grabs, p):
        return dataclasses.replace(
            state, t_reclose=t, reclose_depth=reclose_depth(
                state.pads_exit, state.normals_exit, u.grabs, p))
    return state


def _approach(state: SupervisorState, u: SupervisorInputs,
              p: PhaseParams) -> SupervisorState:
    """The closing gate: near, slow, aligned (or timed out), for the dwell."""
    t = u.t
    # (Each input read only where it decides: `u` may evaluate lazily.)
    near = near_evidence(u.mean_relative, p) and (
        _norm3(_floats(u.object_velocity, 3)) <= p.close_max_speed)
    t_slow = state.t_slow
    if not near:
        t_slow = math.nan
    elif math.isnan(t_slow):
        t_slow = t
    if near:
        left, right = tangential_norms(u.mean_relative, u.planner_normals)
        near = ((left <= p.align_tolerance_m and right <= p.align_tolerance_m)
                or t - t_slow >= p.align_timeout_s - 1e-9)
    t_near = state.t_near
    if not near:
        t_near = math.nan
    elif math.isnan(t_near):
        t_near = t
    if near and t - t_near >= p.close_dwell_s - 1e-9:
        return dataclasses.replace(state, phase=Phase.CLOSING, t_close=t,
                                   t_near=t_near, t_slow=t_slow)
    if _same(t_near, state.t_near) and _same(t_slow, state.t_slow):
        return state                  # unchanged (the caller need not copy)
    return dataclasses.replace(state, t_near=t_near, t_slow=t_slow)


def _same(a: float, b: float) -> bool:
    """a == b, NaN equal to NaN (both: not yet)."""
    return a == b or (math.isnan(a) and math.isnan(b))


def closing_offset(t_close: float, t: float,
                   p: PhaseParams) -> tuple[float, float]:
    """(s, ds/dt): how far the references have moved from the standoff into
    the faces, m and m/s (0 before the closing)."""
    if math.isnan(t_close):
        return 0.0, 0.0
    s, ds, _ = min_jerk((t - t_close) / p.close_duration_s)
    depth = p.standoff + p.squeeze_m
    return depth * s, depth * ds / p.close_duration_s


def retreat_references(state: SupervisorState, t: float, p: PhaseParams):
    """(positions, velocities) (2, 3) of the opening and lifting pads."""
    s, ds, _ = min_jerk((t - state.t_release) / p.retreat_duration_s)
    up = np.array([0.0, 0.0, 1.0])
    move = np.array([-p.retreat_opening_m * n + p.retreat_lift_m * up
                     for n in state.normals_release])
    return (state.pads_release + s * move,
            (ds / p.retreat_duration_s) * move)


def pad_references(state: SupervisorState, t: float, mode: bool,
                   planner, pads, pad_normals, p: PhaseParams):
    """(positions, velocities, normals), each (2, 3), for the IK (u2).
    `planner`: the planner's (positions, velocities, normals) (2, 3),
    read only in APPROACH and CLOSING; `mode`, `pads`, `pad_normals` the
    selector's and the measured ones, read only in CONTACT (None or
    anything will do where they are not read)."""
    if state.phase == Phase.RETREAT:
        pos, vel = retreat_references(state, t, p)
        return pos, vel, state.normals_release
    if state.phase == Phase.CONTACT:
        if mode or math.isnan(state.t_exit):
            # u1 drives the arms (or the exit is not latched yet): u2's
            # references follow the measured pads.
            return (np.asarray(pads).reshape(2, 3), np.zeros((2, 3)),
                    np.asarray(pad_normals).reshape(2, 3))
        return exit_references(state, t, p)
    plan_p, plan_v, normals = (np.asarray(a).reshape(2, 3) for a in planner)
    s, ds = closing_offset(state.t_close, t, p)
    return plan_p + s * normals, plan_v + ds * normals, normals


def exit_references(state: SupervisorState, t: float, p: PhaseParams):
    """(positions, velocities, normals) (2, 3) after a safe exit: the
    latched pads, re-closing along their normals once `t_reclose` is
    set."""
    n = state.normals_exit
    if math.isnan(state.t_reclose):
        return state.pads_exit.copy(), np.zeros((2, 3)), n
    s, ds, _ = min_jerk((t - state.t_reclose) / p.regrasp_close_s)
    move = state.reclose_depth[:, None] * n + np.asarray(
        p.regrasp_offsets, float).reshape(2, 3)
    return (state.pads_exit + s * move, (ds / p.regrasp_close_s) * move, n)


def plain_timeline(state: SupervisorState) -> bool:
    """The object reference is the object timeline itself: after the
    switch, with no safe exit latched and no re-entry."""
    return (not math.isnan(state.t_switch) and math.isnan(state.t_exit)
            and math.isnan(state.t_reentry))


def object_reference(state: SupervisorState, t: float, pads,
                     p: PhaseParams, timeline=None) -> np.ndarray:
    """[p, v, a] (9) of the desired object centre (eq. 26's x_d): before
    the switch and after a safe exit the pads' midpoint at rest, then the
    object timeline, blended in from `p_reentry` after a re-entry.
    `timeline`: `p.object_timeline(state.p0)` if the caller has it."""
    if math.isnan(state.t_switch) or not math.isnan(state.t_exit):
        # The midpoint, at rest (on Python floats: this runs every tick).
        a = np.asarray(pads, float).reshape(6).tolist()
        return np.array([(a[0] + a[3]) * 0.5, (a[1] + a[4]) * 0.5,
                         (a[2] + a[5]) * 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    if timeline is None:
        timeline = contact_timeline(state, p)
    if plain_timeline(state):
        return np.array(object_state(timeline, t - state.t_switch))
    pos, vel, acc = object_trajectory(timeline, t - state.t_switch)
    T = p.regrasp_blend_s
    s, ds, dds = min_jerk((t - state.t_reentry) / T)
    ds, dds = ds / T, dds / T ** 2
    d = pos - state.p_reentry
    pos, vel, acc = (state.p_reentry + s * d, s * vel + ds * d,
                     s * acc + 2.0 * ds * vel + dds * d)
    return np.concatenate([pos, vel, acc])


def decision_override(phase: Phase, decision: float,
                      p: PhaseParams) -> float:
    """The decision passed to the selector: `release_value` once released."""
    return p.release_value if phase == Phase.RETREAT else decision

"""The hand-over supervisor's logic as pure functions (no Drake):
drake_handover.planning.phases and the shared timeline of drake_handover.planning.trajectories."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drake_handover.planning import phases
from drake_handover.planning.phases import (FAR_DECISION, Phase, PhaseParams,
                                   SupervisorInputs, SupervisorState)
from drake_handover.planning.trajectories import (ObjectTimeline, min_jerk,
                                         object_trajectory)

P = PhaseParams(
    standoff=0.005, close_tolerance_m=0.01, close_max_speed=0.03,
    align_tolerance_m=0.0015, align_timeout_s=0.5,
    close_dwell_s=0.05, close_duration_s=0.2, squeeze_m=0.003, lift_m=0.02,
    lift_delay_s=0.1, lift_duration_s=0.2, carry_delay_s=0.5,
    carry_duration_s=0.5, lower_duration_s=0.4, settle_s=0.1,
    place_xy=(0.55, 0.12), place_z=0.547, retreat_opening_m=0.1,
    retreat_lift_m=0.1, retreat_duration_s=0.3, release_value=0.0,
    period=0.001)
GRABS = np.array([[0.6, 0.2, 0.7], [0.6, -0.2, 0.7]])
NORMALS = np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
PADS = GRABS - 0.005 * NORMALS                   # at the standoff
DT = 0.001


def _inputs(t, mode=False, pads=PADS, speed=0.0, tangential=0.0):
    return SupervisorInputs(
        t=t, mode=mode, pads=pads, pad_normals=NORMALS, grabs=GRABS,
        object_velocity=np.array([speed, 0.0, 0.0]),
        mean_relative=pads - GRABS + [tangential, 0.0, 0.0],
        planner_normals=NORMALS)


def _run(state, t0, t1, **kw):
    """Step every DT on [t0, t1); returns the state and the last time."""
    t = t0
    for k in range(int(round((t1 - t0) / DT))):
        t = t0 + k * DT
        state = phases.step(state, _inputs(t, **kw), P)
    return state, t


def test_phase_values_are_named_and_distinct_from_the_selector_modes():
    assert [int(p) for p in Phase] == [0, 1, 2, 3]
    assert [p.name for p in Phase] == ["APPROACH", "CLOSING", "CONTACT",
                                       "RETREAT"]


def test_closing_needs_near_slow_aligned_for_the_dwell():
    s, t = _run(SupervisorState(), 0.0, 0.05)
    # 50 ticks (0 .. 49 ms): the dwell of 50 ms is not complete yet.
    assert s.phase == Phase.APPROACH and s.t_near == 0.0
    s = phases.step(s, _inputs(0.05), P)
    assert s.phase == Phase.CLOSING and s.t_close == 0.05
    # A fast box, or pads too far: never.
    fast, _ = _run(SupervisorState(), 0.0, 0.3, speed=0.2)
    assert fast.phase == Phase.APPROACH and math.isnan(fast.t_near)
    far, _ = _run(SupervisorState(), 0.0, 0.3, pads=PADS - 0.02 * NORMALS)
    assert far.phase == Phase.APPROACH
    # Leaving the gate restarts the dwell.
    s, _ = _run(SupervisorState(), 0.0, 0.03)
    s = phases.step(s, _inputs(0.03, speed=0.2), P)
    assert math.isnan(s.t_near) and math.isnan(s.t_slow)
    s, _ = _run(s, 0.031, 0.031 + 0.05)
    assert s.phase == Phase.APPROACH
    s = phases.step(s, _inputs(0.031 + 0.05), P)
    assert s.phase == Phase.CLOSING


def test_the_closing_gate_reads_the_gated_window_not_a_raw_sample():
    # Every 7th raw grab-point sample is wrong by 30 mm (the pads then look
    # 35 mm off), but the estimator's gated window mean stays at the
    # standoff: the dwell is never reset and the closing starts on time.
    s = SupervisorState()
    for k in range(51):
        u = _inputs(k * DT)
        if k % 7 == 3:
            u = dataclasses.replace(u, grabs=GRABS + [0.03, 0.0, 0.0])
        s = phases.step(s, u, P)
    assert s.phase == Phase.CLOSING and s.t_close == pytest.approx(0.05)
    # A window that is not full yet (NaN mean) is no evidence of near ...
    nan = dataclasses.replace(_inputs(0.0), mean_relative=np.full((2, 3),
                                                                  np.nan))
    assert not phases.near_evidence(nan.mean_relative, P)
    s = phases.step(SupervisorState(), nan, P)
    assert s.phase == Phase.APPROACH and math.isnan(s.t_near)
    # ... and a window mean 2 cm beyond the standoff is far, whatever the
    # raw sample says.
    far = dataclasses.replace(_inputs(0.0), mean_relative=(
        PADS - 0.02 * NORMALS) - GRABS)
    assert not phases.near_evidence(far.mean_relative, P)
    assert phases.near_evidence(_inputs(0.0).mean_relative, P)


def test_unaligned_pads_close_after_the_alignment_timeout_and_dwell():
    s, _ = _run(SupervisorState(), 0.0, 0.5, tangential=0.003)
    assert s.phase == Phase.APPROACH and s.t_slow == 0.0
    assert math.isnan(s.t_near)
    # At the timeout the gate opens; the dwell runs from there.
    s, _ = _run(s, 0.5, 0.55, tangential=0.003)
    assert s.phase == Phase.APPROACH and s.t_near == pytest.approx(0.5)
    s = phases.step(s, _inputs(0.55, tangential=0.003), P)
    assert s.phase == Phase.CLOSING
    # The tangential offset is measured across the normals only.
    offsets = phases.tangential_offsets(
        np.array([[0.003, 0.002, 0.0], [0.0, -0.004, 0.001]]), NORMALS)
    assert_allclose(offsets, [[0.003, 0.0, 0.0], [0.0, 0.0, 0.001]])


def test_the_closing_ramp_moves_the_references_into_the_faces():
    planner = (PADS, np.zeros((2, 3)), NORMALS)
    s = SupervisorState(phase=Phase.CLOSING, t_close=1.0)
    depth = P.standoff + P.squeeze_m
    for t, expect_s in ((0.9, 0.0), (1.0, 0.0), (1.1, 0.5), (1.2, 1.0),
                        (2.0, 1.0)):
        pos, vel, nrm = phases.pad_references(s, t, False, planner, PADS,
                                              NORMALS, P)
        assert_allclose(pos, PADS + depth * expect_s * NORMALS, atol=1e-15)
        assert_allclose(nrm, NORMALS)
    # Mid-ramp the velocity is the min-jerk rate (15/8 at tau = 1/2).
    _, vel, _ = phases.pad_references(s, 1.1, False, planner, PADS,
                                      NORMALS, P)
    assert_allclose(vel, depth * 1.875 / P.close_duration_s * NORMALS)
    # At the end: squeeze inside the grab faces.
    pos, _, _ = phases.pad_references(s, 1.3, False, planner, PADS,
                                      NORMALS, P)
    assert_allclose(pos, GRABS + P.squeeze_m * NORMALS, atol=1e-15)
    # Before any closing: the planner's references untouched.
    pos, vel, _ = phases.pad_references(SupervisorState(), 1.1, False,
                                        planner, PADS, NORMALS, P)
    assert_allclose(pos, PADS)
    assert phases.closing_offset(math.nan, 5.0, P) == (0.0, 0.0)


def test_the_timeline_holds_lifts_carries_lowers_then_releases():
    s = phases.step(SupervisorState(phase=Phase.CLOSING, t_close=0.5),
                    _inputs(1.0, mode=True), P)
    assert s.phase == Phase.CONTACT and s.t_switch == 1.0
    mid = PADS.mean(axis=0)
    assert_allclose(s.p0, mid)
    x = lambda t: phases.object_reference(s, t, PADS, P)  # noqa: E731
    # Hold for lift_delay_s, lift by `lift`, carry, lower onto place_z.
    assert_allclose(x(1.05), [*mid, 0, 0, 0, 0, 0, 0])
    assert_allclose(x(1.3)[:3], mid + [0, 0, 0.02], atol=1e-15)
    assert_allclose(x(1.5)[:3], mid + [0, 0, 0.02], atol=1e-15)
    above = [0.55, 0.12, mid[2] + 0.02]
    assert_allclose(x(2.0)[:3], above, atol=1e-15)
    assert_allclose(x(2.4)[:3], [0.55, 0.12, 0.547], atol=1e-15)
    assert_allclose(x(2.4)[3:], 0.0, atol=1e-12)
    # Mid-lift: halfway, at the min-jerk peak speed, zero acceleration.
    assert_allclose(x(1.2), [*(mid + [0, 0, 0.01]), 0, 0,
                             0.02 * 1.875 / 0.2, 0, 0, 0], atol=1e-12)
    # Before the switch: the pads' midpoint at rest.
    assert_allclose(phases.object_reference(SupervisorState(), 0.3,
                                            PADS + 0.01, P),
                    [*(mid + 0.01), 0, 0, 0, 0, 0, 0])
    # The settle, then the timed release from where the pads are.
    assert P.release_delay_s == pytest.approx(1.5)
    s = phases.step(s, _inputs(2.49, mode=True), P)
    assert s.phase == Phase.CONTACT
    pads_now = PADS + [0.0, 0.0, 0.001]
    s = phases.step(s, _inputs(2.5, mode=True, pads=pads_now), P)
    assert s.phase == Phase.RETREAT and s.t_release == 2.5
    assert_allclose(s.pads_release, pads_now)
    # The retreat opens each pad along its normal and lifts it.
    planner = (PADS, np.zeros((2, 3)), NORMALS)
    pos, vel, nrm = phases.pad_references(s, 2.5, True, planner, PADS,
                                          NORMALS, P)
    assert_allclose(pos, pads_now)
    pos, vel, nrm = phases.pad_references(s, 2.8, True, planner, PADS,
                                          NORMALS, P)
    assert_allclose(pos, pads_now - 0.1 * NORMALS + [0, 0, 0.1], atol=1e-15)
    assert_allclose(vel, 0.0, atol=1e-15)
    assert_allclose(nrm, NORMALS)
    # RETREAT is final.
    assert phases.step(s, _inputs(9.0, mode=True), P) is s


def test_in_contact_u2_follows_the_measured_pads():
    s = SupervisorState(phase=Phase.CONTACT, t_switch=0.0,
                        p0=PADS.mean(axis=0))
    planner = (PADS + 1.0, np.ones((2, 3)), -NORMALS)
    pads = PADS + 0.002
    pos, vel, nrm = phases.pad_references(s, 0.5, True, planner, pads,
                                          NORMALS, P)
    assert_allclose(pos, pads)
    assert_allclose(vel, 0.0)
    assert_allclose(nrm, NORMALS)
    # The selector left contact during the carry: NOT the planner's (which
    # follow the box at the standoff and would open the pads); the measured
    # pads until the exit is latched (tests below).
    pos, vel, nrm = phases.pad_references(s, 0.5, False, planner, pads,
                                          NORMALS, P)
    assert_allclose(pos, pads)
    assert_allclose(vel, 0.0)
    assert_allclose(nrm, NORMALS)


def test_an_exit_after_the_lowering_is_the_release():
    s = SupervisorState(phase=Phase.CONTACT, t_switch=1.0,
                        p0=PADS.mean(axis=0))
    lowered = 1.0 + P.release_delay_s - P.settle_s       # 2.4
    # An exit during the carry or lowering is not a release.
    assert phases.step(s, _inputs(lowered - 0.01), P).phase == Phase.CONTACT
    # Staying in contact after the lowering: not yet (the settle).
    assert phases.step(s, _inputs(lowered + 0.05, mode=True),
                       P).phase == Phase.CONTACT
    # An exit once lowered: the release, at once, from where the pads are.
    r = phases.step(s, _inputs(lowered, pads=PADS + 0.001), P)
    assert r.phase == Phase.RETREAT and r.t_release == lowered
    assert_allclose(r.pads_release, PADS + 0.001)


def test_release_override_values_for_each_rule():
    assert phases.release_value_for("confidence") == 0.0
    for rule in ("threshold", "debounce", "moving_average"):
        assert phases.release_value_for(rule) == FAR_DECISION
    far = PhaseParams(**{**P.__dict__,
                         "release_value": phases.release_value_for("debounce")})
    for phase in Phase:
        expect_conf = 0.0 if phase == Phase.RETREAT else 0.42
        expect_far = FAR_DECISION if phase == Phase.RETREAT else 0.42
        assert phases.decision_override(phase, 0.42, P) == expect_conf
        assert phases.decision_override(phase, 0.42, far) == expect_far


def test_min_jerk_and_the_shared_timeline():
    assert min_jerk(-1.0) == (0.0, 0.0, 0.0)
    assert min_jerk(2.0) == (1.0, 0.0, 0.0)
    s, ds, dds = min_jerk(0.5)
    assert (s, ds, dds) == pytest.approx((0.5, 1.875, 0.0))
    # The derivatives are those of s (central differences).
    for tau in (0.1, 0.3, 0.77):
        h = 1e-6
        assert min_jerk(tau)[1] == pytest.approx(
            (min_jerk(tau + h)[0] - min_jerk(tau - h)[0]) / (2 * h),
            rel=1e-6)
        assert min_jerk(tau)[2] == pytest.approx(
            (min_jerk(tau + h)[1] - min_jerk(tau - h)[1]) / (2 * h),
            rel=1e-5)
    tl = ObjectTimeline(start=np.array([0.6, 0.0, 0.7]), lift=0.03,
                        place_xy=(0.5, 0.2), place_z=0.6,
                        lift_start_s=1.0, lift_duration_s=0.5,
                        carry_start_s=2.0, carry_duration_s=1.0,
                        lower_duration_s=0.5)
    assert tl.end_s == 3.5
    breaks, samples = tl.knots(5.0)
    assert breaks == [0.0, 1.0, 1.5, 2.0, 3.0, 3.5, 5.0]
    # The knots (the hold job's cubic) are where the min-jerk segments
    # (the supervisor's) rest.
    for t, column in zip(breaks, samples.T):
        pos, vel, acc = object_trajectory(tl, t)
        assert_allclose(pos, column, atol=1e-15)
        assert_allclose(vel, 0.0, atol=1e-15)
    assert_allclose(samples[:, -1], [0.5, 0.2, 0.6])


# ---------------------------------------------------------------------------
# The safe exit: an exit from contact while the box is held.
# ---------------------------------------------------------------------------

TOUCHING = GRABS + 0.0005 * NORMALS          # pads on (just into) the faces
PLANNER_AWAY = (GRABS - 0.005 * NORMALS + [0.3, 0.0, 0.0], np.ones((2, 3)),
                NORMALS)                   # the planner chasing a far box


def _held(t_switch=1.0):
    return SupervisorState(phase=Phase.CONTACT, t_switch=t_switch,
                           p0=TOUCHING.mean(axis=0))


def _exit_inputs(t, pads=TOUCHING, grabs=GRABS, mode=False):
    return dataclasses.replace(_inputs(t, mode=mode, pads=pads),
                               grabs=np.asarray(grabs, float))


def test_a_safe_exit_latches_the_pads_and_holds_them():
    s = phases.step(_held(), _exit_inputs(1.2, grabs=GRABS + 0.1), P)
    assert s.phase == Phase.CONTACT and s.t_exit == 1.2
    assert_allclose(s.pads_exit, TOUCHING)
    assert_allclose(s.normals_exit, NORMALS)
    # (With the box between them at the exit, the re-closing starts on the
    # exit's own tick.)
    now = phases.step(_held(), _exit_inputs(1.2), P)
    assert now.t_exit == now.t_reclose == 1.2
    # The box left the pads (grab points 17 cm away): no re-closing, and
    # the references hold the latched pads whatever the planner and the
    # measured pads do (the exit came mid-lift: they do not follow the
    # lift either), past the timed release too (never opened).
    for t in (1.2, 1.3, 2.0, 1.0 + P.release_delay_s + 0.5, 9.0):
        s = phases.step(s, _exit_inputs(t, pads=TOUCHING + 0.01,
                                        grabs=GRABS + 0.1), P)
        assert s.phase == Phase.CONTACT and math.isnan(s.t_reclose)
        pos, vel, nrm = phases.pad_references(
            s, t, False, PLANNER_AWAY, TOUCHING + 0.01, -NORMALS, P)
        assert_allclose(pos, TOUCHING)
        assert_allclose(vel, 0.0)
        assert_allclose(nrm, NORMALS)
        # The decision reaches the selector untouched (it may re-enter).
        assert phases.decision_override(s.phase, 0.7, P) == 0.7
    # Meanwhile the object reference is the pads' midpoint at rest (the
    # contact controller re-latches on it every free tick).
    assert_allclose(phases.object_reference(s, 2.0, TOUCHING + 0.01, P),
                    [*(TOUCHING + 0.01).mean(0), 0, 0, 0, 0, 0, 0])


def test_with_the_box_between_the_pads_they_re_close_along_the_normals():
    s = phases.step(_held(), _exit_inputs(1.05, grabs=GRABS + 0.1), P)
    assert math.isnan(s.t_reclose)
    # Grab points 2 mm beyond the latched pads along the normals (a pad
    # lifted off its face) and 5 mm tangentially: between the pads.
    grabs = TOUCHING + 0.002 * NORMALS + [0.0, 0.0, -0.005]
    between = lambda g: phases.box_between(s.pads_exit,  # noqa: E731
                                           s.normals_exit, g, P)
    assert between(grabs)
    # Slid 4 cm along the faces: still between; 6 cm, or 3 cm off a face
    # along its normal, or no sample: not.
    assert between(grabs + [0.0, 0.0, -0.035])
    assert not between(grabs + [0.0, 0.0, -0.06])
    assert not between(grabs + 0.03 * NORMALS)
    assert not between(np.full((2, 3), np.nan))
    s = phases.step(s, _exit_inputs(1.205, grabs=grabs), P)
    assert s.t_reclose == 1.205
    assert_allclose(s.reclose_depth, [0.002 + P.regrasp_squeeze_m] * 2)
    # The ramp: minimum-jerk along the latched normals, never outward.
    depth = 0.002 + P.regrasp_squeeze_m
    pos, vel, _ = phases.pad_references(s, 1.205 + 0.5 * P.regrasp_close_s,
                                        False, PLANNER_AWAY, TOUCHING,
                                        NORMALS, P)
    assert_allclose(pos, TOUCHING + 0.5 * depth * NORMALS, atol=1e-15)
    assert_allclose(vel, depth * 1.875 / P.regrasp_close_s * NORMALS)
    pos, _, _ = phases.pad_references(s, 3.0, False, PLANNER_AWAY, TOUCHING,
                                      NORMALS, P)
    assert_allclose(pos, TOUCHING + depth * NORMALS, atol=1e-15)
    # Once started the re-closing is kept, even if the box then leaves.
    s2 = phases.step(s, _exit_inputs(1.3, grabs=GRABS + 0.1), P)
    assert s2.t_reclose == 1.205
    # The depth: the normal gap clipped to [0, standoff + close_tolerance].
    far = TOUCHING + 0.5 * NORMALS
    assert_allclose(phases.reclose_depth(TOUCHING, NORMALS, far, P),
                    [P.standoff + P.close_tolerance_m + P.regrasp_squeeze_m] * 2)
    assert_allclose(phases.reclose_depth(TOUCHING, NORMALS,
                                         TOUCHING - 0.002 * NORMALS, P),
                    [P.regrasp_squeeze_m] * 2)


def test_a_re_entry_continues_the_timeline_from_where_the_box_is():
    held = _held(t_switch=1.0)
    tl = lambda t: phases.object_reference(held, t, TOUCHING, P)  # noqa
    # Exit mid-carry (the carry runs 1.5 .. 2.0 s after a 1.0 s switch);
    # the box sags 4 mm while u2 holds the pads; re-entry at 1.7 s.
    s = phases.step(held, _exit_inputs(1.6), P)
    sagged = TOUCHING + [0.0, 0.0, -0.004]
    s = phases.step(s, _exit_inputs(1.7, pads=sagged, mode=True), P)
    assert s.phase == Phase.CONTACT and s.t_reentry == 1.7
    assert math.isnan(s.t_exit) and math.isnan(s.t_reclose)
    mid = sagged.mean(0)
    assert_allclose(s.p_reentry, mid)
    x = lambda t: phases.object_reference(s, t, sagged, P)  # noqa: E731
    # No jump: at the re-entry the box where it is, at rest.
    assert_allclose(x(1.7), [*mid, 0, 0, 0, 0, 0, 0], atol=1e-15)
    # p, v, a continuous and consistent (central differences).
    h = 1e-6
    for t in (1.7 + 1e-4, 1.8, 1.95, 2.15):
        assert_allclose((x(t + h)[:3] - x(t - h)[:3]) / (2 * h), x(t)[3:6],
                        atol=1e-6)
        assert_allclose((x(t + h)[3:6] - x(t - h)[3:6]) / (2 * h),
                        x(t)[6:], atol=1e-4)
    # After the blend: the timeline itself, on its own clock.
    assert_allclose(x(1.7 + P.regrasp_blend_s), tl(1.7 + P.regrasp_blend_s),
                    atol=1e-15)
    assert_allclose(x(2.4)[:3], [0.55, 0.12, 0.547], atol=1e-15)
    # The timed release waits for the blend and the settle.
    t_due = 1.0 + P.release_delay_s                           # 2.5
    t_blended = 1.7 + P.regrasp_blend_s + P.settle_s           # 2.3
    assert t_blended < t_due
    r = phases.step(s, _exit_inputs(t_due, pads=sagged, mode=True), P)
    assert r.phase == Phase.RETREAT
    late = phases.step(phases.step(held, _exit_inputs(1.6), P),
                       _exit_inputs(2.45, pads=sagged, mode=True), P)
    assert late.t_reentry == 2.45
    assert phases.step(late, _exit_inputs(t_due, pads=sagged, mode=True),
                       P).phase == Phase.CONTACT
    assert phases.step(late, _exit_inputs(2.45 + P.regrasp_blend_s
                                          + P.settle_s, pads=sagged,
                                          mode=True), P).phase == \
        Phase.RETREAT
    # A re-entry after the timed release is due: no release on that tick.
    very_late = phases.step(phases.step(held, _exit_inputs(1.6), P),
                            _exit_inputs(3.0, pads=sagged, mode=True), P)
    assert very_late.phase == Phase.CONTACT and very_late.t_reentry == 3.0
    # An exit after such a late re-entry is a release only once blended.
    assert not phases.lowered(late, 2.6, P)
    assert phases.lowered(late, 2.45 + P.regrasp_blend_s, P)


def test_only_the_commanded_release_opens_the_pads():
    """Over a contact phase with the selector flickering in and out until
    2.2 s (then steadily in contact), no reference ever moves a pad outward
    along its normal before the commanded release."""
    rng = np.random.default_rng(3)
    s, t = _held(t_switch=1.0), 1.0
    grabs = TOUCHING + 0.001 * NORMALS
    while s.phase == Phase.CONTACT and t < 6.0:
        t = round(t + 0.005, 6)
        mode = bool(rng.random() < 0.6) or t > 2.2
        pads = TOUCHING + rng.normal(0.0, 0.0005, (2, 3))
        s = phases.step(s, _exit_inputs(t, pads=pads, grabs=grabs,
                                        mode=mode), P)
        if s.phase != Phase.CONTACT:
            break
        pos, _, _ = phases.pad_references(s, t, mode, PLANNER_AWAY, pads,
                                          NORMALS, P)
        # Along the normal the references are never behind the pads'
        # latched (or measured) positions by more than the measured noise.
        outward = np.sum((pos - TOUCHING) * NORMALS, axis=1)
        assert np.all(outward > -0.003), (t, outward)
    assert s.phase == Phase.RETREAT
    assert s.t_release == pytest.approx(max(
        1.0 + P.release_delay_s, s.t_reentry + P.regrasp_blend_s
        + P.settle_s), abs=0.006)


def test_the_re_closing_adds_the_holding_offsets():
    # With regrasp_offsets the re-closed references sit, on top of the
    # normal re-close, where u2's joint impedance exerts the holding force.
    offsets = ((0.0, -0.007, 0.015), (0.0, 0.009, 0.019))
    q = dataclasses.replace(P, regrasp_offsets=offsets)
    s = phases.step(_held(), _exit_inputs(1.05), q)
    assert s.t_reclose == 1.05
    pos, vel, n = phases.exit_references(s, 1.05 + q.regrasp_close_s, q)
    base, _, _ = phases.exit_references(s, 1.05 + P.regrasp_close_s, P)
    assert_allclose(pos - base, offsets, atol=1e-15)
    assert_allclose(vel, 0.0, atol=1e-12)
    # Half-way through the minimum-jerk ramp: half of the move.
    half, _, _ = phases.exit_references(s, 1.05 + q.regrasp_close_s / 2, q)
    base_half, _, _ = phases.exit_references(s, 1.05 + P.regrasp_close_s / 2,
                                             P)
    assert_allclose(half - base_half, 0.5 * np.asarray(offsets), atol=1e-12)


def test_the_float_gate_norms_match_numpys():
    rng = np.random.default_rng(3)
    for _ in range(200):
        m, n = rng.normal(size=(2, 3)), rng.normal(size=(2, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        assert_allclose(phases.tangential_norms(m, n), np.linalg.norm(
            phases.tangential_offsets(m, n), axis=1), rtol=1e-14, atol=0)
    nan = np.full((2, 3), np.nan)
    assert all(math.isnan(v) for v in phases.tangential_norms(nan, n))


def test_the_lift_goes_on_in_steps_until_the_load_is_carried():
    g = dataclasses.replace(P, carry_gate=True, lift_steps_max=3)
    # Not carried yet: every step, and no carry.
    assert g.lift_plan(math.nan) == (3, math.inf)
    # Carried during the first step (0.1-0.3 s): one step, on time.
    assert g.lift_plan(0.25) == (1, 0.0)
    # During the second (0.3-0.5): it is finished, the carry on time.
    assert g.lift_plan(0.35) == (2, 0.0)
    # During the third (0.5-0.7): the carry waits for its end.
    assert g.lift_plan(0.6) == (3, pytest.approx(0.2))
    # After the last step: the carry starts when carried.
    assert g.lift_plan(1.1) == (3, pytest.approx(0.6))
    # Without the gate: one step, the carry on its clock.
    assert P.lift_plan(math.nan) == (1, 0.0)
    s = SupervisorState(phase=Phase.CONTACT, t_switch=1.0,
                        p0=PADS.mean(axis=0))
    mid = PADS.mean(axis=0)
    # Never carried: the lift tops out at 3 steps, nothing is carried,
    # lowered or released.
    x = phases.object_reference(s, 9.0, PADS, g)
    assert_allclose(x[:3], mid + [0, 0, 0.06], atol=1e-15)
    s9 = phases.step(s, dataclasses.replace(_inputs(9.0, mode=True),
                                            load_carried=False), g)
    assert s9.phase == Phase.CONTACT and math.isnan(s9.t_carried)
    assert not phases.lowered(s9, 9.0, g)
    # Carried at 1.6 s (the third step): lifted 6 cm, the carry 0.2 s late,
    # the release 0.2 s late.
    c = phases.step(s, _inputs(1.6, mode=True), g)
    assert c.t_carried == 1.6
    assert phases.carry_shift(c, g) == pytest.approx(0.2)
    assert_allclose(phases.object_reference(c, 1.7, PADS, g)[:3],
                    mid + [0, 0, 0.06], atol=1e-15)
    t_due = 1.0 + 0.2 + g.release_delay_s
    assert phases.step(c, _inputs(t_due - 0.01, mode=True),
                       g).phase == Phase.CONTACT
    assert phases.step(c, _inputs(t_due, mode=True),
                       g).phase == Phase.RETREAT

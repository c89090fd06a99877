"""The per-pad criterion (issue 10, item 3): each pad its own eq. (8) with
d = 3, window, validity and P_i; the selector decides on min_i P_i."""

import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.confidence import rules
from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.systems.pad_confidence_estimator import (
    PadConfidenceEstimator)
from drake_handover.confidence.windows import ScalarWindow

PERIOD = 1 / 240


def _params(**kw):
    base = dict(window=5, dim=3, delta=0.0035, noise_std=0.001)
    base.update(kw)
    return ConfidenceParams(**base)


def _step(system, context, pads, grabs, valid=(1.0, 1.0)):
    system.GetInputPort("system_state").FixValue(context, pads)
    system.GetInputPort("agent_state").FixValue(context, grabs)
    system.GetInputPort("valid").FixValue(context, list(valid))
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    for i in range(update.num_groups()):
        context.SetDiscreteState(i, update.get_vector(i).value())


def test_ports():
    s = PadConfidenceEstimator(_params(), PERIOD)
    sizes = {s.get_output_port(i).get_name(): s.get_output_port(i).size()
             for i in range(s.num_output_ports())}
    assert sizes == {"probability": 1, "probabilities": 2,
                     "estimated_distance": 1, "mean_relative": 6,
                     "measured_distance": 1, "outputs": 11}
    assert s.GetInputPort("valid").size() == 2
    with pytest.raises(ValueError, match="dim"):
        PadConfidenceEstimator(_params(dim=6), PERIOD)


def test_outputs_port_is_the_named_outputs_in_layout_order():
    s = PadConfidenceEstimator(_params(), PERIOD)
    c = s.CreateDefaultContext()
    rng = np.random.default_rng(3)
    for _ in range(7):
        grabs = rng.normal(size=6)
        _step(s, c, grabs + 0.001 * rng.normal(size=6), grabs)
    joined = np.concatenate([s.GetOutputPort(name).Eval(c)
                             for name, _ in s.outputs_layout()])
    assert np.all(np.isfinite(joined))
    np.testing.assert_array_equal(s.GetOutputPort("outputs").Eval(c), joined)


def test_bad_dim():
    with pytest.raises(ValueError, match="dim"):
        PadConfidenceEstimator(_params(dim=6), PERIOD)


def test_each_pad_is_its_own_window_and_p_is_the_minimum():
    p = _params()
    s = PadConfidenceEstimator(p, PERIOD)
    c = s.CreateDefaultContext()
    refs = [ScalarWindow(p), ScalarWindow(p)]
    rng = np.random.default_rng(0)
    for k in range(40):
        # Left pad on its grab point; the right one closing from 6 mm.
        gap = max(0.006 - 0.0002 * k, 0.0)
        pads = np.r_[rng.normal(0, 0.001, 3), gap + rng.normal(0, 0.001),
                     rng.normal(0, 0.001, 2)]
        valid = (1.0, float(k % 7 != 3))      # the right marker drops out
        _step(s, c, pads, np.zeros(6), valid)
        for i, w in enumerate(refs):
            w.update(pads[3 * i:3 * i + 3], valid[i] > 0.5)
        probs = s.GetOutputPort("probabilities").Eval(c)
        npt.assert_array_equal(probs, [w.probability for w in refs])
        assert s.GetOutputPort("probability").Eval(c)[0] == min(probs)
        if k == 10:
            # The 6-D norm would be within 5 mm here; per pad, not both.
            assert probs[0] > 0.99 and probs[1] < 0.01
    assert s.GetOutputPort("probability").Eval(c)[0] > 0.99
    npt.assert_allclose(s.GetOutputPort("mean_relative").Eval(c),
                        np.r_[refs[0].mean_vector, refs[1].mean_vector])
    assert s.GetOutputPort("measured_distance").Eval(c)[0] == max(
        refs[0].measured_distance, refs[1].measured_distance)


def test_measured_distance_is_nan_until_both_pads_are_seen():
    s = PadConfidenceEstimator(_params(), PERIOD)
    c = s.CreateDefaultContext()
    _step(s, c, np.zeros(6), np.zeros(6), (1.0, 0.0))
    assert math.isnan(s.GetOutputPort("measured_distance").Eval(c)[0])


def test_enter_on_both_leave_only_on_a_confident_open_pad():
    # The selector's eq. (9) with hysteresis on min P: entry 0.99, exit 0.01.
    params = rules.RuleParams("confidence", entry_threshold=0.99,
                              exit_threshold=0.01)
    state = rules.initial_state(params)
    seq = [(1.0, 0.5), (1.0, 0.995), (0.5, 0.995), (0.02, 1.0), (0.005, 1.0)]
    modes = []
    for k, (pl, pr) in enumerate(seq):
        state, _ = rules.step(params, state, float(k), [min(pl, pr)])
        modes.append(int(state.mode[0]))
    assert modes == [rules.FREE, rules.CONTACT, rules.CONTACT, rules.CONTACT,
                     rules.FREE]


# ---------------------------------------------------------------------------
# The normal-gap distance (confidence.distance: normal_gap, d = 1).
# ---------------------------------------------------------------------------

from drake_handover.systems.pad_confidence_estimator import (  # noqa: E402
    face_normals, normal_gaps)

# Two grab points 0.4 m apart along y; pads' +z into the box.
GRABS = np.array([0.6, 0.2, 0.7, 0.6, -0.2, 0.7])
NORMALS = np.array([0.0, -1.0, 0.0, 0.0, 1.0, 0.0])


def test_the_normal_gap_ignores_sliding_along_the_faces():
    # At the standoff both gaps are -6 mm; a box slid 25 mm down along
    # the faces (the pads still on them) has gap 0, not 25 mm.
    standoff = GRABS - 0.006 * NORMALS
    npt.assert_allclose(normal_gaps(standoff, GRABS, NORMALS),
                        [-0.006, -0.006], atol=1e-15)
    slid = GRABS + np.tile([0.0, 0.0, 0.025], 2)
    npt.assert_allclose(normal_gaps(slid, GRABS, NORMALS), [0, 0],
                        atol=1e-15)
    # A pad pressed 1 mm into its face: +1 mm; a non-unit normal is
    # normalised; a zero normal is no evidence.
    pressed = GRABS + 0.001 * NORMALS
    npt.assert_allclose(normal_gaps(pressed, GRABS, 3.0 * NORMALS),
                        [0.001, 0.001], atol=1e-15)
    assert np.isnan(normal_gaps(pressed, GRABS, np.zeros(6))).all()


def test_face_normals_follow_the_measured_grab_axis():
    # The box rolled by 0.1 rad about x: the faces' normals turn with it
    # (signed like the pads'), so a pad 25 mm down a tilted face is still
    # at gap 0, where the pad's own normal would read a 2.5 mm gap.
    c, s = math.cos(0.1), math.sin(0.1)
    half = 0.2 * np.array([0.0, c, s])
    centre = np.array([0.6, 0.0, 0.7])
    grabs = np.r_[centre + half, centre - half]
    n = face_normals(grabs, NORMALS)
    npt.assert_allclose(n, [[0, -c, -s], [0, c, s]], atol=1e-15)
    down = 0.025 * np.array([0.0, -s, c])     # along the tilted face
    pads = grabs + np.tile(down, 2)
    npt.assert_allclose(normal_gaps(pads, grabs, n), [0, 0], atol=1e-15)
    assert abs(normal_gaps(pads, grabs, NORMALS)[0]) > 0.002
    # One grab point not finite: the pads' normals.
    grabs[0] = np.nan
    npt.assert_array_equal(face_normals(grabs, NORMALS),
                           NORMALS.reshape(2, 3))


def _gap_estimator(window=5):
    p = _params(window=window, dim=1, delta=0.002)
    return PadConfidenceEstimator(p, PERIOD, distance="normal_gap"), p


def test_normal_gap_estimator_ports_and_checks():
    s, _ = _gap_estimator()
    assert s.GetInputPort("pad_normals").size() == 6
    assert s.GetOutputPort("mean_relative").size() == 6
    with pytest.raises(ValueError, match="dim"):
        PadConfidenceEstimator(_params(), PERIOD, distance="normal_gap")
    with pytest.raises(ValueError, match="distance"):
        PadConfidenceEstimator(_params(), PERIOD, distance="manhattan")


def test_normal_gap_estimator_in_drake():
    s, p = _gap_estimator()
    c = s.CreateDefaultContext()
    s.GetInputPort("pad_normals").FixValue(c, NORMALS)
    ref = [ScalarWindow(p), ScalarWindow(p)]
    rng = np.random.default_rng(3)
    for k in range(30):
        # Left pad on its face, sliding down 1 mm per sample; right pad
        # closing from the 6 mm standoff at 0.4 mm per sample.
        gap_r = min(-0.006 + 0.0004 * k, 0.0)
        noise = rng.normal(0, 0.001, 6)
        pads = GRABS + np.r_[0, 0, -0.001 * k, 0, 0, 0] \
            - np.r_[0, 0, 0, 0, gap_r, 0] + noise
        _step(s, c, pads, GRABS)
        gaps = normal_gaps(pads, GRABS, face_normals(GRABS, NORMALS))
        for i, w in enumerate(ref):
            w.update([gaps[i]], True)
        probs = s.GetOutputPort("probabilities").Eval(c)
        npt.assert_array_equal(probs, [w.probability for w in ref])
        if k == 12:
            # The slide (12 mm) is no evidence; the right pad is 1.2 mm
            # off its face and not yet confident.
            assert probs[0] > 0.99 and probs[1] < 0.99
    assert s.GetOutputPort("probability").Eval(c)[0] > 0.99
    assert s.GetOutputPort("measured_distance").Eval(c)[0] == max(
        ref[0].measured_distance, ref[1].measured_distance)
    # mean_relative: the gated 3-D window means (the closing gate's
    # evidence), NaN until a window is full.
    fresh = s.CreateDefaultContext()
    s.GetInputPort("pad_normals").FixValue(fresh, NORMALS)
    _step(s, fresh, GRABS, GRABS)
    assert np.isnan(s.GetOutputPort("mean_relative").Eval(fresh)).all()
    assert np.isfinite(s.GetOutputPort("mean_relative").Eval(c)).all()


def test_a_pad_tilted_against_its_face_touches_with_its_rim():
    # A 5 cm pad yawed 6 deg against the face, its centre 3 mm off the
    # plane: its rim is 5.2 mm nearer, i.e. 2.2 mm inside (pressing).
    a = math.radians(6.0)
    z = np.array([[math.sin(a), -math.cos(a), 0.0], [0.0, 1.0, 0.0]])
    pads = GRABS - 0.003 * NORMALS
    gaps = normal_gaps(pads, GRABS, NORMALS, z, radius=0.05)
    npt.assert_allclose(gaps, [-0.003 + 0.05 * math.sin(a), -0.003],
                        atol=1e-15)
    # Without a radius (a point pad) the tilt does not enter.
    npt.assert_allclose(normal_gaps(pads, GRABS, NORMALS, z), [-0.003] * 2,
                        atol=1e-15)
    with pytest.raises(ValueError, match="pad_radius"):
        PadConfidenceEstimator(_params(dim=1), PERIOD,
                               distance="normal_gap", pad_radius=-1.0)


def test_mean_relative_is_held_while_a_window_refills():
    p = _params(window=5, dim=1, delta=0.002, max_gap=3)
    s = PadConfidenceEstimator(p, PERIOD, distance="normal_gap")
    c = s.CreateDefaultContext()
    s.GetInputPort("pad_normals").FixValue(c, NORMALS)
    near = GRABS - 0.006 * NORMALS
    for _ in range(5):
        _step(s, c, near, GRABS)
    held = s.GetOutputPort("mean_relative").Eval(c).copy()
    npt.assert_allclose(held, near - GRABS, atol=1e-15)
    # Both markers drop out long enough to empty the windows (stale), then
    # two fresh samples 2 cm off: no full window yet, the mean is held.
    for _ in range(3):
        _step(s, c, near, GRABS, valid=(0.0, 0.0))
    for _ in range(2):
        _step(s, c, near - 0.02 * NORMALS, GRABS)
    npt.assert_array_equal(s.GetOutputPort("mean_relative").Eval(c), held)
    for _ in range(3):
        _step(s, c, near - 0.02 * NORMALS, GRABS)
    npt.assert_allclose(s.GetOutputPort("mean_relative").Eval(c),
                        near - 0.02 * NORMALS - GRABS, atol=1e-15)


def test_the_scalar_gaps_equal_the_numpy_ones():
    # The estimator's per-sample path (`_gaps_scalar`, plain floats)
    # against face_normals + normal_gaps: random poses, tilted pads, a
    # grab point missing, a zero normal.
    from drake_handover.systems.pad_confidence_estimator import _gaps_scalar
    rng = np.random.default_rng(4)
    for k in range(300):
        grabs = np.r_[0.6, 0.2, 0.7, 0.6, -0.2, 0.7] + rng.normal(0, 0.01, 6)
        # Some pads across the face's rim (face_radius 0.05 below).
        pads = grabs + rng.normal(0, 0.005 if k % 2 else 0.05, 6)
        z = NORMALS + rng.normal(0, 0.1, 6)
        if k % 50 == 7:
            grabs[1] = np.nan
        if k % 50 == 9:
            z[3:] = 0.0
        for radius, face in ((0.0, math.inf), (0.05, math.inf), (0.05, 0.05)):
            ref = normal_gaps(pads, grabs, face_normals(grabs, z), z, radius,
                              face)
            got = _gaps_scalar(pads.tolist(), grabs.tolist(), z.tolist(),
                               radius, face)
            npt.assert_allclose(got, ref, rtol=0, atol=1e-15)


def test_a_pad_off_the_face_is_open_wherever_it_is_along_the_normal():
    """A pad in (or past) the face's plane but a metre across it is not
    touching the face: open by its distance to the face's disc.  (The
    arms' start swung a pad through the right face's plane 0.9 m from the
    box, and the criterion switched at 0.3 s.)"""
    face = 0.34
    across = np.array([0.0, 0.0, 0.9] * 2)
    for along in (0.0, 0.002):
        pads = GRABS + along * NORMALS + across
        gaps = normal_gaps(pads, GRABS, NORMALS, face_radius=face)
        npt.assert_allclose(gaps, [-math.hypot(along, 0.9 - face)] * 2,
                            atol=1e-12)
    # Over the face the gap is the plane's: a pad 0.3 m across it, 2 mm
    # pressed in, is in contact.
    pads = GRABS + 0.002 * NORMALS + np.array([0.0, 0.0, 0.3] * 2)
    npt.assert_allclose(normal_gaps(pads, GRABS, NORMALS, face_radius=face),
                        [0.002] * 2, atol=1e-12)
    # The estimator on such samples: never confident of contact.
    p = _params(window=5, dim=1, delta=0.002)
    est = PadConfidenceEstimator(p, PERIOD, distance="normal_gap",
                                 face_radius=face)
    c = est.CreateDefaultContext()
    est.GetInputPort("pad_normals").FixValue(c, NORMALS)
    for _ in range(10):
        _step(est, c, GRABS + across, GRABS)
    assert est.GetOutputPort("probability").Eval(c)[0] < 1e-6
    with pytest.raises(ValueError, match="face_radius"):
        PadConfidenceEstimator(p, PERIOD, distance="normal_gap",
                               face_radius=0.0)


def test_two_contexts_interleaved_equal_each_alone():
    # The scratch windows skip loading a state they wrote themselves; two
    # contexts stepped in turn must still each see their own windows.
    p = _params(window=5, dim=1, delta=0.002, outlier_gate=6.0)
    s = PadConfidenceEstimator(p, PERIOD, distance="normal_gap")
    rng = np.random.default_rng(7)
    streams = [[(GRABS + np.tile([0.0, -off, 0.0], 2)
                 * np.r_[1, 1, 1, 1, -1, 1]
                 + rng.normal(0, 0.001, 6)) for _ in range(30)]
               for off in (0.0, 0.004)]

    def step(c, pads):
        s.GetInputPort("pad_normals").FixValue(c, NORMALS)
        _step(s, c, pads, GRABS)
        return [c.get_discrete_state(i).value().copy()
                for i in range(c.num_discrete_state_groups())]

    alone = []
    for stream in streams:
        c = s.CreateDefaultContext()
        alone.append([step(c, x) for x in stream])
    cs = [s.CreateDefaultContext() for _ in streams]
    for k in range(30):
        for j, c in enumerate(cs):
            got = step(c, streams[j][k])
            for a, b in zip(got, alone[j][k]):
                npt.assert_array_equal(a, b)


def test_interval_normal_gap_estimator_builds_and_presses():
    # The interval P (d = 1) with the closing gate's 3-D windows beside it
    # (those are norms: two-sided); a pad 2.5 mm into its face is contact.
    p = _params(window=5, dim=1, delta=0.0014, delta_in=0.005)
    s = PadConfidenceEstimator(p, PERIOD, distance="normal_gap")
    c = s.CreateDefaultContext()
    s.GetInputPort("pad_normals").FixValue(c, NORMALS)
    pressed = GRABS + 0.0025 * NORMALS       # along the normal: into it
    for _ in range(6):
        _step(s, c, pressed, GRABS)
    assert s.GetOutputPort("probability").Eval(c)[0] > 0.99


def test_every_output_is_its_reference_windows_at_every_sample():
    # The normal-gap estimator with the hand-over's features (gate,
    # staleness law, interval P) against reference windows fed the numpy
    # gaps: wrong samples (the gate and its restart), dropouts (held P,
    # the staleness law), a pad opening; every output, every sample.
    from drake_handover.systems.pad_confidence_estimator import (
        face_normals, normal_gaps)
    p = _params(window=7, dim=1, delta=0.0014, outlier_gate=6.0,
                drift_var=1e-9, delta_in=0.005)
    point = ScalarWindow(_params(window=7, dim=3, delta=0.0014,
                                 outlier_gate=6.0, drift_var=1e-9),
                         with_probability=False)
    s = PadConfidenceEstimator(p, PERIOD, distance="normal_gap",
                               pad_radius=0.05)
    c = s.CreateDefaultContext()
    gaps_ref = [ScalarWindow(p) for _ in range(2)]
    points_ref = [point, ScalarWindow(point.params, with_probability=False)]
    held = np.full(6, np.nan)
    seen = {"contact": False, "rejected": False}
    rng = np.random.default_rng(3)
    inward = NORMALS.reshape(2, 3)
    for k in range(160):
        # Both pads close from 6 mm; the right one opens after k = 100.
        off = np.array([max(0.006 - 0.0002 * k, 0.0),
                        max(0.006 - 0.0002 * k, 0.0) if k < 100 else 0.004])
        pads = (GRABS - (inward * off[:, None]).ravel()
                + rng.normal(0, 0.001, 6))
        grabs = GRABS.copy()
        if k % 9 == 4:
            grabs[:3] += 0.03 * rng.standard_normal(3)     # a wrong sample
        valid = (float(k % 13 not in (5, 6)), float(k % 17 != 8))
        z = NORMALS + rng.normal(0, 0.01, 6)
        s.GetInputPort("pad_normals").FixValue(c, z)
        _step(s, c, pads, grabs, valid)
        g = normal_gaps(pads, grabs, face_normals(grabs, z), z, 0.05)
        rel = (pads - grabs).reshape(2, 3)
        for i in range(2):
            gaps_ref[i].update([g[i]], valid[i] > 0.5)
            points_ref[i].update(rel[i], valid[i] > 0.5)
            if points_ref[i].full:
                held[3 * i:3 * i + 3] = points_ref[i].mean_vector
        probs = [w.probability for w in gaps_ref]
        out = {n: s.GetOutputPort(n).Eval(c) for n in (
            "probability", "probabilities", "estimated_distance",
            "measured_distance", "mean_relative")}
        npt.assert_allclose(out["probabilities"], probs, rtol=0, atol=1e-12)
        npt.assert_allclose(out["probability"], [min(probs)], rtol=0,
                            atol=1e-12)
        for name, attr in (("estimated_distance", "estimated_distance"),
                           ("measured_distance", "measured_distance")):
            values = [getattr(w, attr) for w in gaps_ref]
            ref = math.nan if any(map(math.isnan, values)) else max(values)
            npt.assert_allclose(out[name], [ref], rtol=0, atol=1e-15)
        npt.assert_allclose(out["mean_relative"], held, rtol=0, atol=1e-15)
        seen["contact"] |= out["probability"][0] > 0.99
        seen["rejected"] |= any(w.rejected for w in gaps_ref + points_ref)
    # The run saw contact, rejections and ends with a confident open pad.
    assert seen == {"contact": True, "rejected": True}
    assert out["probability"][0] < 0.01


def test_set_windows_writes_the_windows_and_their_outputs():
    # Emptying every window from outside (a lost criterion): P_i := 0,
    # the distances NaN, mean_relative held; then the windows refill.
    from drake_handover.confidence.windows import make_window
    p = _params()
    s = PadConfidenceEstimator(p, PERIOD)
    c = s.CreateDefaultContext()
    for _ in range(6):
        _step(s, c, np.full(6, 0.0005), np.zeros(6))
    assert s.GetOutputPort("probability").Eval(c)[0] > 0.99
    mean = s.GetOutputPort("mean_relative").Eval(c).copy()
    assert s.windows == [p, p]
    s.set_windows(c, [make_window(q)[0] for q in s.windows])
    npt.assert_array_equal(s.GetOutputPort("probabilities").Eval(c), [0, 0])
    assert math.isnan(s.GetOutputPort("measured_distance").Eval(c)[0])
    npt.assert_array_equal(s.GetOutputPort("mean_relative").Eval(c), mean)
    for k in range(5):
        _step(s, c, np.full(6, 0.0005), np.zeros(6))
        assert s.GetOutputPort("probability").Eval(c)[0] == (
            0.0 if k < 4 else pytest.approx(1.0))
    with pytest.raises(ValueError, match="windows"):
        s.set_windows(c, [make_window(p)[0]])

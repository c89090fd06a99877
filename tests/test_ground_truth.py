"""scene/truth.py on synthetic arrays: the one metric vocabulary."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drake_handover.scene import truth as gt


def _offsets(T=11):
    """The box centre in each pad's frame: still until k = 5, then the box
    slides 2 mm (left pad) and 7 mm (right pad) along the pads' x."""
    t = np.linspace(0.0, 1.0, T)
    off = np.zeros((T, 2, 3))
    off[:, 0] = [0.0, 0.0, 0.02]
    off[:, 1] = [0.0, 0.0, 0.02]
    ramp = np.clip((t - 0.5) / 0.5, 0.0, 1.0)
    off[:, 0, 0] += 0.002 * ramp
    off[:, 1, 0] += 0.007 * ramp
    return t, off


def test_slip_is_the_maximum_over_both_pads():
    t, off = _offsets()
    slip = gt.slip_series(t, off, t_ref=0.2)
    # Before the slide nothing moved; at the end the right pad's 7 mm wins.
    assert_allclose(slip[:6], 0.0, atol=1e-15)
    assert slip[-1] == pytest.approx(0.007)
    # The left pad alone would have said 2 mm.
    left = np.linalg.norm(off[:, 0] - off[2, 0], axis=1)
    assert left[-1] == pytest.approx(0.002)
    assert gt.window_max(t, slip, 0.2, 0.8) == pytest.approx(0.007 * 0.6)
    assert gt.window_max(t, slip, 2.0, 3.0) is None


def test_slip_reference_is_the_first_sample_at_or_after_t_ref():
    t, off = _offsets()
    # From t_ref = 0.75 (sample 8, ramp 0.6) on, the displacement is
    # measured from there: at the end 0.4 of the slide.
    slip = gt.slip_series(t, off, t_ref=0.75)
    assert slip[8] == pytest.approx(0.0, abs=1e-15)
    assert slip[-1] == pytest.approx(0.007 * 0.4)
    # Past the end: the last sample.
    assert gt.slip_series(t, off, t_ref=5.0)[-1] == 0.0


def test_dropped_only_where_the_mask_holds():
    t, off = _offsets()
    off[-1, 1, 0] += 0.05           # the box leaves the right pad
    slip = gt.slip_series(t, off, t_ref=0.0)
    assert gt.dropped(slip, t >= 0.0, drop_slip_m=0.03)
    assert not gt.dropped(slip, t <= 0.9, drop_slip_m=0.03)
    assert not gt.dropped(slip, t >= 0.0, drop_slip_m=0.1)


def test_on_table_and_place_error():
    assert gt.on_table([0.6, 0.1, 0.505], z_rest=0.5, rest_tolerance_m=0.01)
    assert not gt.on_table([0.6, 0.1, 0.52], 0.5, 0.01)
    # On the floor, far below.
    assert not gt.on_table([0.6, 0.1, 0.05], 0.5, 0.01)
    assert gt.place_error([0.63, 0.14, 0.5], [0.6, 0.1]) == pytest.approx(0.05)


def test_touching_and_gaps():
    T = 3
    wrench = np.zeros((12, T))
    wrench[5, 1:] = 1.0              # the left pad's normal force from k = 1
    wrench[9:12, 2] = [0.1, 0.1, 0.1]   # right: |f| = 0.17 N at k = 2
    touch = gt.touching(wrench, touch_force_n=0.2)
    assert touch.tolist() == [[False, False], [True, False], [True, False]]
    pads = np.zeros((T, 2, 3))
    grabs = np.zeros((T, 2, 3))
    grab_z = np.zeros((T, 2, 3))
    grab_z[:, 0] = [0.0, 1.0, 0.0]
    grab_z[:, 1] = [0.0, -1.0, 0.0]
    pads[:, 0] = [0.0, 0.004, 0.0]       # 4 mm outside the left face
    pads[:, 1] = [0.0, 0.001, 0.0]       # 1 mm INSIDE the right face
    geometry = gt.TrueGeometry(pads=pads, pad_z=-grab_z, grabs=grabs,
                               grab_z=grab_z, box_in_pads=np.zeros((T, 2, 3)))
    gap = gt.gaps(geometry, touch)
    assert_allclose(gap[:, 0], [0.004, 0.0, 0.0])
    assert_allclose(gap[:, 1], 0.0)
    assert gt.first_time(np.array([0.0, 0.1, 0.2]), touch.all(axis=1)) is None
    assert gt.first_time(np.array([0.0, 0.1, 0.2]), touch[:, 0]) == 0.1


def _transitions(*rows):
    return [{"time_s": t, "from": 1 - to, "to": to} for t, to in rows]


def test_false_entries_are_entries_with_a_pad_open():
    t = np.arange(6) * 0.1
    gap = np.array([[0.05, 0.05], [0.02, 0.0], [0.0, 0.0], [0.0, 0.0],
                    [0.0, 0.012], [0.0, 0.0]])
    tr = _transitions((0.15, 1), (0.25, 0), (0.3, 1), (0.4, 0), (0.45, 1))
    false = gt.false_entries(t, tr, gap, 0.01)
    # 0.15 s reads the sample at 0.1 s (a pad 2 cm open); 0.3 s: closed;
    # 0.45 s reads 0.4 s (the right pad 12 mm open).  Exits never count.
    assert [f["time_s"] for f in false] == [0.15, 0.45]
    assert_allclose(false[1]["gap_m"], [0.0, 0.012])
    assert gt.false_entries(t, tr, gap, 0.03) == []
    assert gt.sample_index(t, -1.0) == 0 and gt.sample_index(t, 0.35) == 3


def test_false_exits_are_exits_while_both_pads_touch_before_the_release():
    t = np.arange(10) * 0.1
    touch = np.ones((10, 2), bool)
    touch[3, 1] = False                    # the right pad off at 0.3 s
    touch[8:] = False                      # both off after the release
    tr = _transitions((0.05, 1), (0.2, 0), (0.25, 1), (0.35, 0),
                      (0.4, 1), (0.7, 0), (0.85, 1), (0.9, 0))
    # Without a release every exit with both pads touching is false:
    # 0.2 (touching), 0.35 (reads 0.3: one pad off -> not false), 0.7.
    assert [f["time_s"] for f in gt.false_exits(t, tr, touch)] == \
        [0.2, 0.7]
    # The robots' release at 0.703 s: the exit at 0.7 s was answered by it
    # within the slack (the release itself); at 0.9 s the pads are off.
    out = gt.false_exits(t, tr, touch, t_release=0.703, slack=0.005)
    assert [f["time_s"] for f in out] == [0.2]
    # A release long after the exit does not excuse it.
    out = gt.false_exits(t, tr, touch, t_release=0.8, slack=0.005)
    assert [f["time_s"] for f in out] == [0.2, 0.7]
    # Entries never count as exits.
    assert gt.false_exits(t, _transitions((0.2, 1)), touch) == []


def test_true_geometry_is_the_plants_kinematics_and_the_box_faces():
    """Per sample: the pads' poses are the arms plant's forward kinematics,
    the grab normals are +-y of the box rotation (bit for bit the
    quaternion's matrix), the grab points the face centres, and the box
    centre is expressed in each pad's frame."""
    from drake_handover.control.rotation import quaternion_to_rotation
    from drake_handover.scenario import load_scenario
    from drake_handover.scene.plant import make_arms_plant
    from conftest import SCENARIOS

    sc = load_scenario(SCENARIOS / "handover.yaml")
    arms = make_arms_plant(sc)
    rng = np.random.default_rng(3)
    T = 5
    q = arms.q0[:, None] + 0.2 * rng.standard_normal((14, T))
    robot = np.vstack([q, np.zeros((14, T))])
    quat = rng.standard_normal((4, T))          # not normalised
    box = np.vstack([quat, rng.uniform(-1, 1, (3, T)), np.zeros((6, T))])
    g = gt.true_geometry(sc, robot, box)
    ctx = arms.plant.CreateDefaultContext()
    half = 0.5 * sc.world.box_size[1]
    for k in range(T):
        arms.plant.SetPositions(ctx, q[:, k])
        R_B = quaternion_to_rotation(box[:4, k])
        p_B = box[4:7, k]
        for i, (frame, sign) in enumerate(zip(arms.pads, (1.0, -1.0))):
            X = frame.CalcPoseInWorld(ctx)
            np.testing.assert_array_equal(g.pads[k, i], X.translation())
            np.testing.assert_array_equal(g.pad_z[k, i],
                                          X.rotation().matrix()[:, 2])
            np.testing.assert_array_equal(g.grab_z[k, i], sign * R_B[:, 1])
            np.testing.assert_array_equal(g.grabs[k, i],
                                          p_B + half * sign * R_B[:, 1])
            np.testing.assert_array_equal(g.box_in_pads[k, i],
                                          X.inverse().multiply(p_B))

"""Wrong samples and dropouts (issue 10, item 2): adversarial sample streams
through the windows of eq. (8), scalar path == vector path."""

import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.confidence.windows import ScalarWindow, WindowBank


def _params(**kw):
    base = dict(window=10, dim=3, delta=0.005, noise_std=0.001,
                outlier_gate=6.0, max_gap=20)
    base.update(kw)
    return ConfidenceParams(**base)


def _run(params, stream, valid=None):
    """P after each sample, by the scalar and the vector path (equal)."""
    s, b = ScalarWindow(params), WindowBank(params, 1)
    out = []
    for k, x in enumerate(stream):
        ok = True if valid is None else bool(valid[k])
        s.update(x, ok)
        b.update(np.reshape(x, (1, -1)), [ok])
        assert s.probability == pytest.approx(b.probability[0], abs=1e-12)
        npt.assert_allclose(s.get_state(), b.get_state(0), rtol=1e-12,
                            atol=1e-15)
        out.append(s.probability)
    return np.array(out)


def _contact(n, seed=0, sigma=0.001):
    return np.random.default_rng(seed).normal(0.0, sigma, (n, 3))


def test_all_nan_never_claims_contact():
    p = _run(_params(), np.full((200, 3), np.nan))
    assert (p == 0.0).all()


def test_burst_of_wrong_samples_at_the_first_sample():
    # The window's first samples are wrong (30 mm off); the gate needs a
    # full window, so they enter, the clean ones then fail the gate until
    # the restart; P is never high on the wrong evidence and contact is
    # found once the window holds clean samples only.
    x = _contact(120)
    x[:5] += [0.03, 0.0, 0.0]
    p = _run(_params(), x)
    assert p[:14].max() < 0.01
    assert p[-1] > 0.99


def test_burst_of_wrong_samples_in_steady_contact_is_no_evidence():
    x = _contact(200)
    x[100:104] += [0.0, 0.03, 0.0]       # fewer than ceil(T/2) in a row
    p = _run(_params(), x)
    assert p[20:].min() > 0.99


def test_a_real_move_restarts_the_window_and_holds_p_meanwhile():
    x = _contact(200)
    x[100:] += [0.02, 0.0, 0.0]          # the pad really left
    p = _run(_params(), x)
    assert p[99] > 0.99
    # ceil(T/2) = 5 rejections restart the window from those 5 (the
    # evidence of the move), 5 more fill it: P held meanwhile, and 0 from
    # the T-th sample after the move (it took 5 + T = 15 when the new
    # window began at the 5th alone).
    assert p[100:109].min() > 0.99
    assert p[109:].max() < 1e-6


def test_window_refilled_after_an_occlusion_keeps_p_held():
    # In contact, the marker drops out for 50 samples (> max_gap = 20):
    # the window is emptied, P is held (no false exit), and refills from
    # the fresh samples only.
    x = _contact(200)
    valid = np.ones(200, bool)
    valid[80:130] = False
    p = _run(_params(), x, valid)
    assert p[20:].min() > 0.99
    s = ScalarWindow(_params())
    for k in range(135):
        s.update(x[k], valid[k])
    assert s.count == 5                  # emptied at the gap, 5 fresh since


def test_occlusion_before_contact_holds_zero():
    x = np.tile([0.02, 0.0, 0.0], (100, 1)) + _contact(100)
    valid = np.ones(100, bool)
    valid[30:] = False
    assert _run(_params(), x, valid).max() == 0.0


def test_without_max_gap_old_samples_are_kept():
    x = _contact(100)
    valid = np.ones(100, bool)
    valid[40:90] = False
    s = ScalarWindow(_params(max_gap=0))
    for k in range(100):
        s.update(x[k], valid[k])
    assert s.count == 10 and s.probability > 0.99


def _calibration_error(gate: float) -> float:
    """Static truths spread around delta; 20 % of the samples 30 mm off in
    a random direction.  The largest gap between binned mean P and the
    frequency of truth within delta."""
    rng = np.random.default_rng(3)
    n, T = 4000, 15
    p = _params(window=T, max_gap=0, outlier_gate=gate)
    truth = rng.uniform(0.0, 0.008, n)[:, None] * _unit(rng, n)
    bank = WindowBank(p, n)
    for _ in range(3 * T):
        x = truth + rng.normal(0.0, 0.001, (n, 3))
        wrong = rng.random(n) < 0.2
        x[wrong] += 0.03 * _unit(rng, int(wrong.sum()))
        bank.update(x)
    prob = bank.probability
    inside = np.linalg.norm(truth, axis=1) <= p.delta
    worst = 0.0
    for lo, hi in ((0.0, 0.1), (0.1, 0.9), (0.9, 1.0)):
        sel = (prob >= lo) & (prob <= hi)
        assert sel.sum() > 50
        worst = max(worst, abs(inside[sel].mean() - prob[sel].mean()))
    return worst


def test_gated_posterior_is_calibrated_with_20_percent_wrong_samples():
    # As tests/test_confidence.py checks without outliers; without the gate
    # the wrong samples make P wrong by far more.
    assert _calibration_error(6.0) < 0.06
    assert _calibration_error(0.0) > 0.15


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_bad_max_gap():
    with pytest.raises(ValueError, match="max_gap"):
        _params(max_gap=-1)
    with pytest.raises(ValueError, match="max_gap"):
        _params(model="trend")
    assert math.isnan(ScalarWindow(_params()).measured_distance)


# ---- the staleness law (drift_var): P decays, the window is never emptied --

def _drift(**kw):
    base = dict(window=10, dim=1, delta=0.0014, noise_std=0.001,
                outlier_gate=6.0, drift_var=4e-9)
    base.update(kw)
    return ConfidenceParams(**base)


def test_drift_law_decays_p_in_an_occlusion_but_never_exits():
    # In contact, the marker drops out for 400 samples: nothing is emptied,
    # P decays as the variance grows by gap * q (never to the exit
    # threshold 0.01: that needs s >= 80 delta), and the first fresh sample
    # gives the window's own P back.
    p = _drift()
    x = _contact(600)[:, :1] * 0.5
    valid = np.ones(600, bool)
    valid[100:500] = False
    out = _run(p, x, valid)
    assert out[20:100].min() > 0.99
    assert np.all(np.diff(out[100:500]) <= 1e-15)       # monotone decay
    assert out[499] < 0.9 and out[100:500].min() > 0.01
    assert out[500] > 0.99                               # fresh evidence
    s = ScalarWindow(p)
    for k in range(300):
        s.update(x[k], valid[k])
    assert s.count == 10 and s.gap == 200


def test_drift_law_never_enters_on_old_evidence():
    # P <= 2 Phi(delta / s) - 1 with s^2 = sigma^2 / T + gap q, which
    # decreases with the gap: an open pad's window (6 mm off) never rises
    # past delta_p without a fresh sample, however long the dropout.
    p = _drift()
    x = np.full((3000, 1), -0.006) + _contact(3000)[:, :1]
    valid = np.ones(3000, bool)
    valid[50:] = False
    out = _run(p, x, valid)
    assert out.max() < 0.5
    s2 = p.noise_std ** 2 / p.window + np.arange(1, 2951) * p.drift_var
    bound = 2 * 0.5 * (1 + np.vectorize(math.erf)(
        p.delta / np.sqrt(2 * s2))) - 1
    assert np.all(out[50:] <= bound + 1e-12)


def test_drift_law_then_a_real_move_after_the_occlusion():
    # The pad opened 20 mm during the occlusion: the first fresh samples
    # fail the median gate, ceil(T/2) of them restart the window, and P
    # falls to 0 once it is full of the new evidence; it never claims
    # contact on the mixed window.
    p = _drift()
    x = _contact(300)[:, :1] * 0.5
    x[150:] -= 0.02
    valid = np.ones(300, bool)
    valid[100:150] = False
    out = _run(p, x, valid)
    assert out[150:].max() < 0.99
    assert out[150 + 10 - 1:].max() < 1e-6


def test_drift_law_is_calibrated_when_the_truth_walks_in_a_dropout():
    # The law's model: the distance constant over the window, then a
    # random walk of q per update through a dropout.  P (binned) matches
    # the frequency of |truth now| <= delta; holding the window's P
    # instead (q = 0, what emptying-and-holding reports) is far off.
    def error(q):
        rng = np.random.default_rng(5)
        n, T, steps = 8000, 15, 600
        bank = WindowBank(_drift(window=T, drift_var=q, outlier_gate=0.0), n)
        truth = rng.uniform(-0.003, 0.003, n)
        for _ in range(T):
            bank.update((truth + rng.normal(0, 0.001, n))[:, None])
        for _ in range(steps):
            truth = truth + rng.normal(0, math.sqrt(1e-9), n)
            bank.update(np.full((n, 1), np.nan))
        prob = bank.probability
        inside = np.abs(truth) <= 0.0014
        worst = 0.0
        for lo, hi in ((0.0, 0.2), (0.2, 0.5), (0.5, 0.8), (0.8, 1.0)):
            sel = (prob >= lo) & (prob <= hi)
            assert sel.sum() > 100
            worst = max(worst, abs(inside[sel].mean() - prob[sel].mean()))
        return worst
    assert error(1e-9) < 0.03
    assert error(0.0) > 0.15


# ---- the contact interval [-delta, delta_in]: pressing into a face ---------

def test_interval_p_keeps_a_pressing_pad_in_contact():
    # A pad 2.5 mm into its (compliant) face, with wrong samples and
    # dropouts: |gap| <= delta says "open" (P -> 0, an exit), the interval
    # P(-delta <= gap <= delta_in) says contact; scalar == vector path.
    x = 0.0025 + _contact(300)[:, :1]
    x[::5] += 0.004                      # gated or not, never "open"
    valid = np.ones(300, bool)
    valid[100:180] = False
    both = _run(_drift(), x, valid)
    one = _run(_drift(delta_in=0.005), x, valid)
    assert both[20:100].max() < 0.01 and both[180:].max() < 0.01
    assert one[20:100].min() > 0.99 and one[180:].min() > 0.99
    # Aged evidence decays, but not to an exit within the dropout.
    assert one[179] < one[100] and one[100:180].min() > 0.5


def test_interval_p_is_zero_past_the_plane():
    # The gap is to the face's plane: a pad far "past" it (at home, both
    # pads are between the planes, gap ~ +0.35 m) is no contact.
    x = 0.35 + _contact(50)[:, :1]
    assert _run(_drift(delta_in=0.005), x).max() == 0.0


def test_interval_p_is_calibrated():
    rng = np.random.default_rng(8)
    n, T = 40000, 15
    p = _drift(window=T, delta_in=0.001, drift_var=0.0, outlier_gate=0.0)
    truth = rng.uniform(-0.005, 0.002, n)
    bank = WindowBank(p, n)
    for _ in range(T):
        bank.update((truth + rng.normal(0, 0.001, n))[:, None])
    prob = bank.probability
    inside = (truth >= -p.delta) & (truth <= p.delta_in)
    for lo, hi in ((0.0, 0.1), (0.1, 0.9), (0.9, 1.0)):
        sel = (prob >= lo) & (prob <= hi)
        assert sel.sum() > 200
        assert abs(inside[sel].mean() - prob[sel].mean()) < 0.03


def test_interval_needs_d_1():
    with pytest.raises(ValueError, match="delta_in"):
        _params(delta_in=0.005)

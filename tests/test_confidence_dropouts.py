"""Wrong samples and dropouts (issue 10, item 2): adversarial sample streams
through the windows of eq. (8), scalar path == vector path."""

import math

import numpy as np
import numpy.testing as npt
import pytest

from drake_handover.confidence import ConfidenceParams
from drake_handover.windows import ScalarWindow, WindowBank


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
    # ceil(T/2) = 5 rejections, then T samples to refill, P held meanwhile.
    assert p[100:113].min() > 0.99
    assert p[113:].max() < 1e-6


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

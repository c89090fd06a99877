"""object_filter.ObjectFilter through dropouts and wrong samples (numpy)."""

import numpy as np
from numpy.testing import assert_allclose

from drake_handover.planning.object_filter import ObjectFilter

DT = 0.001


def _track(f, v=np.array([0.3, 0.0, 0.0]), t1=1.0, rate=240.0, noise=0.0,
           rng=None):
    """Feed a box moving at v for t1 s, sampled at `rate`; returns the
    true position at the end."""
    every = int(round(1.0 / (rate * DT)))
    for k in range(int(round(t1 / DT))):
        f.predict(DT)
        if k % every == 0:
            z = v * k * DT
            if noise:
                z = z + rng.normal(0.0, noise, 3)
            f.update(z)
    return v * t1


def test_a_long_dropout_holds_the_box_after_hold_s():
    v = np.array([0.3, 0.0, 0.0])
    for hold_s in (0.05, 0.1):
        f = ObjectFilter(0.001, hold_s=hold_s)
        last = _track(f, v)
        assert_allclose(f.velocity, v, atol=0.02)
        for _ in range(3000):                 # a 3 s dropout
            f.predict(DT)
        # It moved on for at most about |v| hold_s, then held: velocity
        # and acceleration zero, no drift.
        drift = f.position - last
        assert 0.0 < drift[0] <= 0.3 * hold_s + 0.005
        assert_allclose(f.velocity, 0.0)
        assert_allclose(f.acceleration, 0.0)
        held = f.position
        for _ in range(1000):
            f.predict(DT)
        assert_allclose(f.position, held)
    # Without a hold (the default) the same dropout extrapolates the box
    # away by about |v| velocity_decay_s (the 147 mm of issue 10).
    f = ObjectFilter(0.001)
    last = _track(f, v)
    for _ in range(3000):
        f.predict(DT)
    assert f.position[0] - last[0] > 0.2


def test_the_first_sample_after_a_dropout_is_taken_as_new():
    f = ObjectFilter(0.001, hold_s=0.05, gate=6.0)
    _track(f)
    for _ in range(2000):
        f.predict(DT)
    # The box is 4 cm from the held estimate: the grown covariance lets
    # the gate accept it, and the estimate goes there.
    z = f.position + [0.04, 0.0, 0.0]
    assert f.update(z)
    assert np.linalg.norm(f.position - z) < 0.005


def test_the_gate_rejects_a_wrong_sample_in_steady_tracking():
    rng = np.random.default_rng(0)
    f = ObjectFilter(0.001, hold_s=0.05, gate=6.0)
    true = _track(f, noise=0.001, rng=rng)
    f.predict(DT)
    before = f.position
    # A 3 cm outlier (mocap.outlier_magnitude's default): rejected.
    assert not f.update(true + [0.0, 0.03, 0.0])
    assert_allclose(f.position, before)
    # A true sample is used.
    assert f.update(true + 0.3 * np.array([1.0, 0.0, 0.0]) * DT)

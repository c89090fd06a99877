"""discrete_damping: the damping a 1 kHz controller can apply."""

import numpy as np
import numpy.testing as npt

from drake_handover.control.discrete_damping import (DAMPING_BOUND,
                                                     limit_damping)


def _explicit_damper(D, inertia, h, delay, steps=400):
    """|v| after `steps` of v_{k+1} = v_k - h D / I v_{k-delay}, v_0 = 1."""
    v = [1.0] * (delay + 1)
    for _ in range(steps):
        v.append(v[-1] - h * D / inertia * v[-1 - delay])
    return abs(v[-1])


def test_the_last_iiwa_joint_is_stable_only_with_the_limit():
    # The opening law's damping on link 7 (I = 0.001 kg m^2): 3 N m s/rad
    # of the pad's rotation and 1 of the joint's, with one tick of delay.
    h, inertia, D = 1e-3, 1e-3, 4.0
    assert _explicit_damper(D, inertia, h, delay=1) > 1e3
    limited = limit_damping(np.array([[D]]), [inertia], h)[0, 0]
    npt.assert_allclose(h * limited / inertia, DAMPING_BOUND)
    assert _explicit_damper(limited, inertia, h, delay=1) < 1e-6


def test_joints_within_the_bound_keep_their_damping_and_psd_holds():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((4, 4))
    D = A @ A.T + np.diag([0.0, 0.0, 0.0, 20.0])
    inertia = np.array([10.0, 10.0, 10.0, 1e-3])
    out = limit_damping(D, inertia, 1e-3)
    npt.assert_allclose(out[:3, :3], D[:3, :3])
    npt.assert_allclose(out, out.T)
    assert np.linalg.eigvalsh(out).min() >= -1e-12
    assert 1e-3 * out[3, 3] / inertia[3] <= DAMPING_BOUND + 1e-12

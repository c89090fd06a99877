"""kernels/contact_law_kernel.py: the compiled contact law gives the numpy
law's quantities (control/contact_law.py) on random arms and grasps, on the
controllers' real arms, and the same errors on a singular posture."""

import numpy as np
import pytest

from drake_handover.control import contact_law
from drake_handover.kernels import contact_law_kernel

N = 14


def _case(seed, real_arms=None):
    rng = np.random.default_rng(seed)
    if real_arms is None:
        J_blk = np.zeros((12, N))
        J_blk[:6, :7] = rng.normal(size=(6, 7))
        J_blk[6:, 7:] = rng.normal(size=(6, 7))
        A = rng.normal(size=(N, N))
        M = A @ A.T + N * np.eye(N)
        H = 5.0 * rng.normal(size=N)
        Jdot_v = rng.normal(size=12)
        r = np.array([0.0, 0.2, 0.0]) + 0.05 * rng.normal(size=3)
    else:
        model, q0 = real_arms
        x = np.concatenate([q0 + 0.1 * rng.normal(size=N),
                            rng.normal(size=N)])
        t = model.terms(x)
        M, H, J_blk, Jdot_v = t.M, t.H, t.J_blk, t.Jdot_v
        r = 0.5 * (t.p_pads[0] - t.p_pads[1])
    Rq, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    inertia = Rq @ np.diag(rng.uniform(0.01, 0.05, 3)) @ Rq.T
    return (M, H, J_blk, Jdot_v, r, inertia, rng.uniform(0.5, 3.0),
            rng.normal(size=N), rng.normal(size=N), rng.normal(size=3),
            rng.normal(size=3), 0.01 * rng.normal(size=6),
            np.diag(rng.uniform(10, 1000, 6)), np.diag(rng.uniform(1, 50, 6)),
            rng.uniform(0.1, 400, 12))


def _assert_same(a, b):
    for got, want in ((a.u1u, b.u1u), (a.P, b.P), (a.basis, b.basis),
                      (a.tau_damp, b.tau_damp), (a.J, b.J),
                      (a.model.B, b.model.B), (a.model.c, b.model.c),
                      (a.model.B_reduced, b.model.B_reduced)):
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=0,
                                   atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("seed", range(6))
def test_kernel_equals_the_numpy_law(seed):
    args = _case(seed)
    _assert_same(contact_law_kernel.contact_law(*args),
                 contact_law.contact_law(*args))


def test_kernel_equals_the_numpy_law_on_the_real_arms():
    from drake_handover.scenario import load_scenario
    from drake_handover.scene.plant import make_arms_plant
    from drake_handover.systems.arm_model import ArmModel
    arms = make_arms_plant(load_scenario("scenarios/hold.yaml"))
    model = ArmModel(arms.plant, arms.pads)
    for seed in range(3):
        args = _case(seed, (model, arms.q0))
        _assert_same(contact_law_kernel.contact_law(*args),
                     contact_law.contact_law(*args))


def test_singular_posture_raises_like_the_numpy_law():
    args = list(_case(0))
    args[2] = np.zeros((12, N))            # no Jacobian: A = 0
    for law in (contact_law.contact_law, contact_law_kernel.contact_law):
        with pytest.raises(np.linalg.LinAlgError):
            law(*args)

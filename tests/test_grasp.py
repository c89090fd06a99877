"""The numerics of projected inverse dynamics, eqs. (19)-(27), on random
and analytic matrices (no MultibodyPlant): the package's fused
`contact_law` against the equation-by-equation oracle (grasp_oracle.py),
and the QP of eq. (27)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from drake_handover.control import contact_law

from drake_handover.control import grasp_qp

import grasp_oracle as grasp

N = 14


def _pad_rotation(z):
    z = np.asarray(z, float) / np.linalg.norm(z)
    x = np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


# Left pad at the box's +y face pushes along -y, right pad along +y.
R_PADS = [_pad_rotation([0, -1, 0]), _pad_rotation([0, 1, 0])]
P_PADS = np.array([[0.0, 0.2, 0.0], [0.0, -0.2, 0.0]])


def _random_case(seed):
    rng = np.random.default_rng(seed)
    J_blk = grasp.stacked_jacobian(rng.normal(size=(6, 7)),
                                   rng.normal(size=(6, 7)))
    A = rng.normal(size=(N, N))
    M = A @ A.T + N * np.eye(N)
    H = 5.0 * rng.normal(size=N)
    G = grasp.grasp_matrix(P_PADS, P_PADS.mean(axis=0))
    J_c = grasp.constraint_jacobian(G, J_blk)
    P = grasp.projector(J_c)
    return rng, J_blk, M, H, G, J_c, P


def _limits(mu=0.8, f_min=2.0, f_max=200.0):
    return [grasp_qp.PadLimits(mu=mu, gamma=0.02, dx=0.05, dy=0.05,
                            f_min=f_min, f_max=f_max)] * 2


def _obj(G, J_blk, mass=1.5):
    return grasp.object_model(G, J_blk, mass,
                              contact_law.box_inertia(mass, [0.3, 0.4, 0.3]),
                              np.zeros(6))


def _kkt_wrenches(M, H, J_blk, J_c, G, tau, obj=None):
    """Independent oracle: the arms and the rigid box solved as one linear
    system: M qdd + H = tau - J_blk^T F (arms), J_c qdd = 0 (grasp),
    G F = M_o J qdd - w_g (box; no object, G F = 0)."""
    K = np.zeros((N + 12 + 6, N + 12))
    rhs = np.zeros(N + 12 + 6)
    K[:N, :N], K[:N, N:], rhs[:N] = M, J_blk.T, tau - H
    K[N:N + 12, :N] = J_c
    K[N + 12:, N:] = G
    if obj is not None:
        K[N + 12:, :N] = -obj.M_o @ obj.J
        rhs[N + 12:] = -obj.w_g
    sol, *_ = np.linalg.lstsq(K, rhs, rcond=None)
    assert_allclose(K @ sol, rhs, atol=1e-9)
    return sol[:N], sol[N:]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_projector_properties(seed):
    _, J_blk, M, H, G, J_c, P = _random_case(seed)
    assert np.linalg.matrix_rank(J_c) == 6      # the internal motions
    assert_allclose(P, P.T, atol=1e-12)         # symmetric
    assert_allclose(P @ P, P, atol=1e-12)       # idempotent
    assert_allclose(J_c @ P, 0.0, atol=1e-12)   # eq. (19): J_c P = 0
    # The pads' relative motion is what J_c forbids: a common rigid motion
    # of both pads (a twist in range(G^T)) is allowed.
    qd = P @ np.random.default_rng(seed).normal(size=N)
    V = J_blk @ qd
    assert_allclose(V, G.T @ np.linalg.lstsq(G.T, V, rcond=None)[0],
                    atol=1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_projection_equals_the_pseudo_inverse_forms(seed):
    _, J_blk, M, H, G, J_c, P = _random_case(seed)
    proj = grasp.grasp_projection(G, J_blk)
    assert_allclose(proj.J_c, J_c, atol=1e-10)
    assert_allclose(proj.P, P, atol=1e-10)
    assert_allclose(proj.JcT_pinv, np.linalg.pinv(J_c.T), atol=1e-10)
    assert_allclose(proj.G_pinv, np.linalg.pinv(G), atol=1e-12)
    Q = proj.constrained_basis
    assert_allclose(Q.T @ Q, np.eye(6), atol=1e-12)
    assert_allclose((np.eye(N) - P) @ Q, Q, atol=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_pad_matrices_closed_form(seed):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(2, 3)) * 0.3
    X = contact_law.two_pad_matrices(0.5 * (p[0] - p[1]))
    G = grasp.grasp_matrix(p, p.mean(axis=0))
    assert_allclose(X[:, :6].T, G, atol=1e-15)
    assert_allclose(X[:, 6:12], np.linalg.pinv(G), atol=1e-12)
    Z = X[:, 12:]
    assert_allclose(G @ Z, 0.0, atol=1e-15)
    assert np.linalg.matrix_rank(Z) == 6


def _composed_law(M, H, J_blk, Jdot_v, p_pads, inertia_W, mass, v, posture,
                  v_d, a_d, x_err, K, D, d_int):
    """The per-step law from the equation-by-equation functions."""
    G = grasp.grasp_matrix(p_pads, p_pads.mean(axis=0))
    proj = grasp.grasp_projection(G, J_blk)
    Jdot_o = proj.G_pinv.T @ Jdot_v
    obj = grasp.object_model(G, J_blk, mass, inertia_W, Jdot_o, proj.G_pinv)
    M_aug, H_aug = M + obj.M_add, H + obj.H_add
    M_c = grasp.constrained_inertia(proj.P, M_aug)
    xd_err = obj.J @ v - np.r_[np.zeros(3), v_d]
    imp = grasp.cartesian_impedance(obj.J, M_c, proj.P, H_aug, Jdot_o,
                                    np.r_[np.zeros(3), a_d], xd_err, x_err,
                                    K, D, tau_0=H_aug - posture)
    model = grasp.predicted_wrench_model(M_aug, H_aug, proj.P, M_c, None, G,
                                         imp.u1u, obj, proj)
    y = d_int * (J_blk @ v)
    W_d = proj.G_pinv @ (G @ y) - y
    return proj, imp, model, J_blk.T @ W_d


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_fused_contact_law_equals_the_composed_equations(seed):
    rng, J_blk, M, H, *_ = _random_case(seed)
    p_pads = P_PADS + rng.normal(size=(2, 3)) * 0.05
    args = dict(Jdot_v=rng.normal(size=12), inertia_W=contact_law.box_inertia(
        1.5, [0.3, 0.4, 0.3]), mass=1.5, v=rng.normal(size=N),
        posture=rng.normal(size=N), v_d=rng.normal(size=3),
        a_d=rng.normal(size=3), x_err=0.01 * rng.normal(size=6),
        K=np.diag(rng.uniform(10, 1000, 6)), D=np.diag(rng.uniform(1, 50, 6)),
        d_int=rng.uniform(0.1, 400, 12))
    proj, imp, model, tau_damp = _composed_law(M, H, J_blk, p_pads=p_pads,
                                               **args)
    d_int = args.pop("d_int")
    law = contact_law.contact_law(M, H, J_blk,
                                  r=0.5 * (p_pads[0] - p_pads[1]),
                                  internal_damping=d_int, **args)
    Q = law.basis
    # The package's law and the oracle agree within 1e-12 of each
    # quantity's largest entry.
    for fused, oracle in ((law.P, proj.P), (Q @ Q.T, np.eye(N) - proj.P),
                          (law.u1u, imp.u1u), (law.model.B, model.B),
                          (law.model.c, model.c),
                          (law.model.B_reduced, model.B @ Q),
                          (law.tau_damp, tau_damp)):
        assert_allclose(fused, oracle, rtol=0,
                        atol=1e-12 * np.abs(oracle).max())


@pytest.mark.parametrize("cone", grasp_qp.CONE_TYPES)
def test_reduced_qp_equals_full_qp(cone):
    rng, J_blk, M, H, G, J_c, P = _random_case(9)
    obj = _obj(G, J_blk)
    M_aug, H_aug = M + obj.M_add, H + obj.H_add
    M_c = grasp.constrained_inertia(P, M_aug)
    model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, J_c, G,
                                         3.0 * rng.normal(size=N), obj)
    full = grasp_qp.GraspQP(N, _limits(), cone, moment_weight=1.0).solve(
        P, model, R_PADS)
    basis = grasp.grasp_projection(G, J_blk).constrained_basis
    red = grasp_qp.GraspQP(N, _limits(), cone, moment_weight=1.0,
                        reduced=6).solve(P, model, R_PADS, basis)
    assert full.success and red.success
    assert_allclose(red.wrenches_local, full.wrenches_local, atol=2e-3)
    I_P = np.eye(N) - P
    assert_allclose(I_P @ red.u1c, I_P @ full.u1c, atol=2e-3)


@pytest.mark.parametrize("seed", [0, 1])
def test_constrained_acceleration_eq23(seed):
    rng, J_blk, M, H, G, J_c, P = _random_case(seed)
    M_c = grasp.constrained_inertia(P, M)
    assert np.linalg.matrix_rank(M_c) == N
    Mc_inv = np.linalg.inv(M_c)
    # P M_c^-1 P = M_c^-1 P: eq. (23)'s qdd lies in the allowed motions.
    assert_allclose(P @ Mc_inv @ P, Mc_inv @ P, atol=1e-10)
    tau = 10.0 * rng.normal(size=N)
    qdd = grasp.constrained_acceleration(M_c, P, tau, H)
    assert_allclose(P @ M @ qdd + P @ H, P @ tau, atol=1e-9)   # eq. (21)
    assert_allclose(J_c @ qdd, 0.0, atol=1e-9)
    qdd_kkt, _ = _kkt_wrenches(M, H, J_blk, J_c, G, tau)
    # Without an object load G F = 0; eq. (23) is the constrained dynamics.
    assert_allclose(qdd, qdd_kkt, atol=1e-8)


def test_torque_split_eq25():
    rng, *_, P = _random_case(3)
    u1u, u1c = rng.normal(size=N), rng.normal(size=N)
    tau = contact_law.split_torque(P, u1u, u1c)
    assert_allclose(P @ tau, P @ u1u, atol=1e-12)
    assert_allclose(tau - P @ tau, u1c - P @ u1c, atol=1e-12)


def test_grasp_matrix_analytic():
    G = grasp.grasp_matrix(P_PADS, np.zeros(3))
    # Equal and opposite squeezes along y produce no object wrench.
    F = np.zeros(12)
    F[4], F[10] = -5.0, 5.0
    assert_allclose(G @ F, 0.0)
    # Two upward forces of 1 N: 2 N up, no moment about the midpoint.
    F = np.zeros(12)
    F[5] = F[11] = 1.0
    assert_allclose(G @ F, [0, 0, 0, 0, 0, 2.0])
    # One upward force at +y produces a moment +x (r x f = y x z = x).
    F = np.zeros(12)
    F[5] = 1.0
    assert_allclose(G @ F, [0.2, 0, 0, 0, 0, 1.0])


def test_cartesian_impedance_decouples_object_acceleration():
    rng, J_blk, M, H, G, J_c, P = _random_case(4)
    M_c = grasp.constrained_inertia(P, M)
    J = grasp.object_jacobian(G, J_blk)
    K, D = np.full(6, 100.0), np.full(6, 20.0)
    x_err, xd_err = rng.normal(size=6) * 0.01, rng.normal(size=6) * 0.1
    xdd_d = rng.normal(size=6)
    tau_0 = rng.normal(size=N)
    imp = grasp.cartesian_impedance(J, M_c, P, H, np.zeros(6), xdd_d,
                                    xd_err, x_err, K, D, tau_0=tau_0)
    tau = contact_law.split_torque(P, imp.u1u, rng.normal(size=N))
    qdd = grasp.constrained_acceleration(M_c, P, tau, H)
    expected = xdd_d - np.linalg.solve(imp.Lambda_c, D * xd_err + K * x_err)
    assert_allclose(J @ qdd, expected, atol=1e-8)


@pytest.mark.parametrize("cone", grasp_qp.CONE_TYPES)
@pytest.mark.parametrize("seed", [0, 5])
def test_qp_solution_inside_every_cone(cone, seed):
    rng, J_blk, M, H, G, J_c, P = _random_case(seed)
    obj = _obj(G, J_blk)
    M_aug, H_aug = M + obj.M_add, H + obj.H_add
    M_c = grasp.constrained_inertia(P, M_aug)
    u1u = 3.0 * rng.normal(size=N)
    model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, J_c, G, u1u,
                                         obj)
    limits = _limits()
    qp = grasp_qp.GraspQP(N, limits, cone)
    sol = qp.solve(P, model, R_PADS)
    assert sol.success and qp.failures == 0
    # The "true" wrench: the independent constrained-dynamics solution for
    # the torque actually sent.
    tau = contact_law.split_torque(P, u1u, sol.u1c)
    qdd, F_true = _kkt_wrenches(M, H, J_blk, J_c, G, tau, obj)
    local = contact_law.to_pad_frames(F_true, R_PADS)
    assert_allclose(local, sol.wrenches_local, atol=1e-7)
    for i in range(2):
        assert grasp_qp.cone_violation(local[6 * i:6 * i + 6], limits[i]) < 1e-6
    # The box's weight and inertia are carried: the vertical forces sum to
    # m (a_z + g).
    a_o = obj.J @ qdd
    assert_allclose(F_true[5] + F_true[11], 1.5 * (a_o[5] + 9.81), atol=1e-6)


def held_box_model(mass=1.5):
    """(G, J_blk, P, model) of case 7 holding a box of `mass` still."""
    rng, J_blk, M, H, G, J_c, P = _random_case(7)
    obj = _obj(G, J_blk, mass)
    M_aug, H_aug = M + obj.M_add, H + obj.H_add
    M_c = grasp.constrained_inertia(P, M_aug)
    # u1u holding the arms and the box still: P u1u = P H_aug.
    model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, J_c, G, H_aug,
                                         obj)
    return G, J_blk, P, model


def _squeeze(mass, mu, cone="socp"):
    _, _, P, model = held_box_model(mass)
    sol = grasp_qp.GraspQP(N, _limits(mu=mu, f_min=0.5), cone).solve(
        P, model, R_PADS)
    assert sol.success
    return sol.wrenches_local[5], sol.wrenches_local[11]


@pytest.mark.parametrize("cone", grasp_qp.CONE_TYPES)
def test_minimal_squeeze_scales_with_weight_and_friction(cone):
    base = np.array(_squeeze(1.5, 0.8, cone))
    heavy = np.array(_squeeze(3.0, 0.8, cone))
    slippery = np.array(_squeeze(1.5, 0.4, cone))
    # The least squeeze holds half the weight per pad on the friction cone
    # (the inscribed pyramid needs 1/cos(pi/8) more).
    scale = 1.0 if cone == "socp" else 1.0 / np.cos(np.pi / 8)
    assert_allclose(base, scale * 1.5 * 9.81 / 2 / 0.8, rtol=1e-3)
    assert np.all(heavy > 1.9 * base)
    assert_allclose(slippery / base, 2.0, rtol=0.02)


def _augmented_model(seed, mass=1.5):
    """A random two-pad case and its predicted wrench model with the box's
    load: (J_blk, M, H, G, J_c, P, model)."""
    _, J_blk, M, H, G, J_c, P = _random_case(seed)
    obj = _obj(G, J_blk, mass)
    M_aug, H_aug = M + obj.M_add, H + obj.H_add
    M_c = grasp.constrained_inertia(P, M_aug)
    model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, J_c, G, H_aug,
                                         obj)
    return J_blk, M, H, G, J_c, P, model


def test_failed_solve_keeps_last_feasible_and_counts():
    J_blk, M, H, G, J_c, P, model = _augmented_model(8)
    qp = grasp_qp.GraspQP(N, _limits(), "socp")
    good = qp.solve(P, model, R_PADS)
    assert good.success
    # A box of 1e5 kg: no squeeze under f_max can hold its weight.
    heavy = _obj(G, J_blk, 1e5)
    M_aug, H_aug = M + heavy.M_add, H + heavy.H_add
    M_c = grasp.constrained_inertia(P, M_aug)
    bad_model = grasp.predicted_wrench_model(M_aug, H_aug, P, M_c, J_c, G,
                                             H_aug, heavy)
    bad = qp.solve(P, bad_model, R_PADS)
    assert not bad.success and qp.failures == 1
    assert_allclose(bad.u1c, good.u1c)
    assert np.all(np.isfinite(bad.wrenches_local))


def test_hold_keeps_the_last_u1c_and_predicts_its_wrenches():
    """hold / hold_at: no solve, the last feasible u1c, the model's
    pad-local wrenches at it (hold_at given them in the world)."""
    P, model = _augmented_model(9)[5:]
    qp = grasp_qp.GraspQP(N, _limits(), "socp")
    solved = qp.solve(P, model, R_PADS)
    assert solved.success
    assert_allclose(qp.last_u1c, solved.u1c)
    held = qp.hold(model, R_PADS)
    assert held.success and held.solve_time_s == 0.0
    assert_allclose(held.u1c, solved.u1c)
    assert_allclose(held.wrenches_local, solved.wrenches_local, atol=1e-9)
    at = qp.hold_at(model(qp.last_u1c), R_PADS)
    assert_allclose(at.wrenches_local, held.wrenches_local)
    # The solution's u1c is a copy: changing it leaves the held one.
    held.u1c[:] = 0.0
    assert_allclose(qp.last_u1c, solved.u1c)

"""Grip-load coupling (grip_load.py) and the QP's load case (grasp_qp.py)
on the analytic two-pad grasp of test_grasp.py (no MultibodyPlant)."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

import grasp_oracle as grasp
from drake_handover.control import contact_law

from drake_handover.control import grasp_qp

from drake_handover.control import grip_load
from tests.test_grasp import N, R_PADS, _limits, held_box_model


def _held_box(mass=1.5):
    G, J_blk, P, model = held_box_model(mass)
    return G, P, model, grasp.grasp_projection(G, J_blk)


def test_envelope_takes_a_rising_load_and_ramps_down():
    h, tau = 0.001, 0.5
    held = np.zeros(12)
    push = np.r_[0, 0, 0, -25.0, 0, 0, 0, 0, 0, -25.0, 0, 0]
    held = grip_load.envelope_step(held, push, h, tau)
    assert_allclose(held, push)                     # at once
    for _ in range(500):                            # the push is gone
        held = grip_load.envelope_step(held, np.zeros(12), h, tau)
    assert_allclose(held, push * math.exp(-1.0), rtol=1e-9)
    # No estimate (NaN): ramps down toward zero too.
    nan = grip_load.envelope_step(push, np.full(12, np.nan), h, tau)
    assert_allclose(nan, push * math.exp(-h / tau))
    one_inf = np.zeros(12)
    one_inf[7] = np.inf
    assert_allclose(grip_load.envelope_step(push, one_inf, h, tau),
                    push * math.exp(-h / tau))
    # The comparison is on the pads' forces only: a larger moment with a
    # smaller force ramps down.
    moment = np.r_[5.0, 0, 0, -20.0, 0, 0, 0, 0, 0, -20.0, 0, 0]
    held = grip_load.envelope_step(push, moment, h, tau)
    assert_allclose(held, moment + (push - moment) * math.exp(-h / tau))


def test_filtered_prediction_matches_the_observer_without_a_push():
    """The observer is a first-order low-pass of the true wrenches (r_dot =
    K (tau_ext - r)); eq. (1) filters the model's prediction the same way,
    so a squeeze that the model predicts right leaves d = 0 however fast it
    changes, and a push shows as its own low-passed wrench."""
    G, P, model, proj = _held_box()
    K, h = 100.0, 0.001
    rng = np.random.default_rng(0)
    F_f, F_obs = np.zeros(12), np.zeros(12)
    push = np.zeros(12)
    for k in range(300):
        u1c = 20.0 * rng.normal(size=N)          # a squeeze that jumps
        if k == 100:
            push = np.r_[0, 0, 0, 25.0, 0, 0, 0, 0, 0, 25.0, 0, 0]
        d = grip_load.unmodelled_wrenches(F_obs, F_f)
        if k < 100:
            assert_allclose(d, 0.0, atol=1e-9)
        truth = model(u1c) + push
        F_obs = F_obs + K * h * (truth - F_obs)  # the observer
        F_f = grip_load.prediction_filter_step(F_f, model(u1c), K, h)
    assert_allclose(d, push * (1 - (1 - K * h) ** 199), atol=1e-9)


@pytest.mark.parametrize("cone", grasp_qp.CONE_TYPES)
def test_load_case_raises_the_squeeze_to_hold_an_observed_push(cone):
    G, P, model, proj = _held_box()
    mu, mu_load = 0.3, 0.6
    load_limits = _limits(mu=mu_load, f_min=0.5)
    qp = grasp_qp.GraspQP(N, _limits(mu=mu, f_min=0.5), cone, reduced=6,
                          load_limits=load_limits)
    basis = proj.constrained_basis
    base = qp.solve(P, model, R_PADS, basis)
    # No load case now: the model's squeeze, the weight's at mu.
    plain = grasp_qp.GraspQP(N, _limits(mu=mu, f_min=0.5), cone,
                             reduced=6).solve(P, model, R_PADS, basis)
    assert_allclose(base.wrenches_local, plain.wrenches_local, atol=1e-3)
    scale = 1.0 if cone == "socp" else 1.0 / math.cos(math.pi / 8)
    assert_allclose(base.wrenches_local[[5, 11]],
                    scale * 1.5 * 9.81 / 2 / mu, rtol=2e-3)
    # A 50 N horizontal push along the faces: 25 N of shear per pad on top
    # of half the weight; the load case needs |shear| / mu_load.
    offset = proj.G_pinv @ [0, 0, 0, 50.0, 0, 0]
    pushed = qp.solve(P, model, R_PADS, basis, load_offset=offset)
    assert pushed.success
    # (The inscribed pyramid needs up to 1/cos(pi/8) more, by direction.)
    need = math.hypot(25.0, 1.5 * 9.81 / 2) / mu_load
    squeeze = pushed.wrenches_local[[5, 11]]
    assert np.all(squeeze > 0.99 * need)
    assert np.all(squeeze < 1.01 * scale * need)
    F_load = model(pushed.u1c) + offset
    local = contact_law.to_pad_frames(F_load, R_PADS)
    for i, lim in enumerate(load_limits):
        assert grasp_qp.cone_violation(local[6 * i:6 * i + 6], lim) < 1e-3
    # A push along the pads' normal unloads one pad: the squeeze rises by
    # about the push, so that pad keeps f_min (the loaded one then carries
    # the weight), both inside the load cones.
    normal = proj.G_pinv @ [0, 0, 0, 0, 50.0, 0]
    along = qp.solve(P, model, R_PADS, basis, load_offset=normal)
    local = contact_law.to_pad_frames(model(along.u1c) + normal, R_PADS)
    assert along.success
    for i, lim in enumerate(load_limits):
        assert grasp_qp.cone_violation(local[6 * i:6 * i + 6], lim) < 1e-3
    assert max(local[5], local[11]) > 50.0
    # A load the model over-estimates (a person still holding the box)
    # never lowers the squeeze below the model's.
    lift = proj.G_pinv @ [0, 0, 0, 0, 0, 10.0]
    lighter = qp.solve(P, model, R_PADS, basis, load_offset=lift)
    assert_allclose(lighter.wrenches_local, base.wrenches_local, atol=1e-3)


def test_a_load_beyond_the_limits_gets_the_most_squeeze_not_a_failure():
    G, P, model, proj = _held_box()
    limits = _limits(mu=0.3, f_min=0.5, f_max=60.0)
    qp = grasp_qp.GraspQP(N, limits, "socp", reduced=6,
                          load_limits=_limits(mu=0.6, f_min=0.5, f_max=60.0))
    basis = proj.constrained_basis
    # 100 N along the faces: 50 N of shear per pad needs 85 N > f_max.
    offset = proj.G_pinv @ [0, 0, 0, 100.0, 0, 0]
    sol = qp.solve(P, model, R_PADS, basis, load_offset=offset)
    assert sol.success and qp.failures == 0
    assert_allclose(sol.wrenches_local[[5, 11]], 60.0, rtol=1e-3)
    local = sol.wrenches_local
    for i, lim in enumerate(limits):       # the model's case still holds
        assert grasp_qp.cone_violation(local[6 * i:6 * i + 6], lim) < 1e-3


def test_pad_wrench_observer_sees_a_static_load_only_while_active():
    """PadWrenchObserver on the arms' model held still (FixValue) by the
    torque that balances known pad wrenches: it reports them (all 12,
    moments too) after a few 1/K, and NaN while the controller is
    inactive."""
    from pydrake.systems.analysis import Simulator
    from drake_handover.systems.pad_wrench_observer import PadWrenchObserver
    from tests.test_support_estimator import _torque_holding
    from drake_handover.scene.plant import make_arms_plant
    from drake_handover.scenario import load_scenario

    arms = make_arms_plant(load_scenario("scenarios/hold.yaml"))
    with pytest.raises(ValueError, match="gain"):
        PadWrenchObserver(arms.plant, arms.pads, gain=1000.0)
    F = np.r_[0.1, 0.0, 0.3, 25.0, -30.0, 7.0, -0.1, 0.0, -0.3, 25.0, 30.0,
              7.0]
    x, tau = _torque_holding(arms, F)
    obs = PadWrenchObserver(arms.plant, arms.pads, gain=100.0)
    ctx = obs.CreateDefaultContext()
    obs.GetInputPort("robot_state").FixValue(ctx, x)
    obs.GetInputPort("actuation").FixValue(ctx, tau)
    status = obs.GetInputPort("controller_status")
    status.FixValue(ctx, [1.0, 0.0, 0.0, 0.0])
    sim = Simulator(obs, ctx)
    sim.AdvanceTo(0.01)
    assert np.all(np.isnan(obs.GetOutputPort("pad_wrenches").Eval(ctx)))
    status.FixValue(ctx, [1.0, 0.0, 0.0, 1.0])
    sim.AdvanceTo(0.11)          # 10 / K
    assert_allclose(obs.GetOutputPort("pad_wrenches").Eval(ctx), F,
                    atol=1e-3 * np.abs(F).max())


@pytest.mark.parametrize("cone", ["socp", "pyramid"])
def test_the_rows_left_out_of_a_solve_change_nothing(cone):
    """The load case's rows that their model-case twins imply are left out
    of each solve (bound +inf): the same solution as with every row, for
    pushes that load or unload the pads, along and across their faces."""
    G, P, model, proj = _held_box()
    basis = proj.constrained_basis
    make = lambda: grasp_qp.GraspQP(   # noqa: E731
        N, _limits(mu=0.3, f_min=2.0, f_max=150.0), cone, reduced=6,
        moment_weight=1e-3,
        load_limits=_limits(mu=0.6, f_min=2.0, f_max=150.0))
    qp, every_row = make(), make()
    every_row._load._same[:] = False           # nothing left out
    every_row._load._same_unrelaxed[:] = False
    every_row._load._all_same = False
    seen = []
    spy = qp._load._lin_eval.UpdateCoefficients
    qp._load._lin_eval = type("Spy", (), {"UpdateCoefficients": (
        lambda self, A, lb, ub: (seen.append(int(np.isinf(ub).sum())),
                                 spy(A, lb, ub)))})()
    for push in ([0, 0, 0, 20.0, 0, 0], [0, 0, 0, 0, 40.0, 0],
                 [0, 0, 0, 0, 0, -30.0], [2.0, 0, 1.0, 0, 0, 10.0]):
        offset = proj.G_pinv @ push
        a = qp.solve(P, model, R_PADS, basis, load_offset=offset)
        b = every_row.solve(P, model, R_PADS, basis, load_offset=offset)
        assert a.success and b.success
        assert_allclose(a.wrenches_local, b.wrenches_local, atol=2e-3)
    assert min(seen) > 0                       # rows were left out

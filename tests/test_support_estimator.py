"""SupportEstimator: the LeafSystem on its own context (FixValue), on the
arms' model held still with a known load on the pads."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator

from drake_handover.scene.plant import make_arms_plant
from drake_handover.scenario import load_scenario
from drake_handover.systems.support_estimator import (SupportEstimator,
                                                      SupportParams)

W = 14.7


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("scenarios/takeback.yaml"))


def _torque_holding(arms, F):
    """The torque that holds the arms still while the box pushes the pads
    with -F (F: the pads' wrenches on the box, [m, f] per pad, world)."""
    plant = arms.plant
    ctx = plant.CreateDefaultContext()
    g = -plant.CalcGravityGeneralizedForces(ctx)
    J = np.vstack([plant.CalcJacobianSpatialVelocity(
        ctx, JacobianWrtVariable.kV, f, np.zeros(3), plant.world_frame(),
        plant.world_frame()) for f in arms.pads])
    x = np.concatenate([plant.GetPositions(ctx), np.zeros(14)])
    return x, g + J.T @ F


def _run(arms, F, grabs_z=np.nan, z_d=0.7, t=0.3, **kw):
    est = SupportEstimator(arms.plant, arms.pads, SupportParams(
        weight=W, window=20, window_sigma=0.03, **kw))
    ctx = est.CreateDefaultContext()
    x, tau = _torque_holding(arms, F)
    est.GetInputPort("robot_state").FixValue(ctx, x)
    est.GetInputPort("actuation").FixValue(ctx, tau)
    est.GetInputPort("desired_object_state").FixValue(
        ctx, np.r_[0.6, 0.0, z_d, np.zeros(6)])
    est.GetInputPort("mocap_grab_points").FixValue(
        ctx, [0.6, 0.2, grabs_z, 0.6, -0.2, grabs_z])
    est.GetInputPort("mocap_valid").FixValue(ctx, [np.isfinite(grabs_z)])
    sim = Simulator(est, ctx)
    sim.AdvanceTo(t)
    out = {name: est.GetOutputPort(name).Eval(ctx)[0] for name in (
        "pad_support", "share_observer", "share_mocap", "share",
        "probability")}
    return est, ctx, out


def _load(share):
    F = np.zeros(12)
    F[5] = F[11] = 0.5 * share * W
    return F


def test_the_robots_carry_everything(arms):
    _, _, out = _run(arms, _load(1.0))
    npt.assert_allclose(out["pad_support"], W, rtol=1e-3)
    npt.assert_allclose(out["share"], 1.0, rtol=1e-3)
    assert out["probability"] < 1e-12
    assert np.isnan(out["share_mocap"])


def test_nobody_on_the_pads_means_p_near_one(arms):
    _, _, out = _run(arms, _load(0.0))
    npt.assert_allclose(out["pad_support"], 0.0, atol=1e-3)
    assert out["probability"] > 1 - 1e-12


def test_squeeze_alone_is_not_support(arms):
    """Equal and opposite horizontal squeezes carry no weight."""
    F = _load(1.0)
    F[4], F[10] = -25.0, 25.0
    _, _, out = _run(arms, F)
    npt.assert_allclose(out["pad_support"], W, rtol=1e-3)


def test_residual_is_a_first_order_lag(arms):
    _, _, out = _run(arms, _load(1.0), t=1.0 / 60.0, observer_gain=60.0)
    # One time constant: 1 - 1/e of the load (the first sample starts it).
    npt.assert_allclose(out["share_observer"], 1 - np.exp(-1), atol=0.04)


def test_the_mocap_share_needs_its_reference(arms):
    # The box 1 cm above the desired height the whole time: that is the
    # reference (the robots carry it all), so s_m = 1.
    _, _, out = _run(arms, _load(1.0), grabs_z=0.71, z_d=0.70)
    npt.assert_allclose(out["share_mocap"], 1.0, atol=1e-9)
    npt.assert_allclose(out["share"], 1.0, atol=1e-3)


def _learn_then_hold(arms, bias_F, load_F, t_learn=0.3, t_end=0.6, **kw):
    """Free space until t_learn with the model's error looking like bias_F
    on the pads (the arms held still by a torque the model does not
    explain), then the box's load_F on top.  Returns the outputs at t_end
    and at t_learn."""
    est = SupportEstimator(arms.plant, arms.pads, SupportParams(
        weight=W, window=20, window_sigma=0.03,
        bias_learning_until_s=t_learn, **kw), arms=arms)
    ctx = est.CreateDefaultContext()
    x, tau_free = _torque_holding(arms, bias_F)
    est.GetInputPort("robot_state").FixValue(ctx, x)
    est.GetInputPort("actuation").FixValue(ctx, tau_free)
    est.GetInputPort("desired_object_state").FixValue(
        ctx, np.r_[0.6, 0.0, 0.7, np.zeros(6)])
    est.GetInputPort("mocap_grab_points").FixValue(ctx, np.zeros(6))
    est.GetInputPort("mocap_valid").FixValue(ctx, [0.0])
    sim = Simulator(est, ctx)
    sim.AdvanceTo(t_learn - 0.01)
    before = {n: est.GetOutputPort(n).Eval(ctx)[0]
              for n in ("pad_support", "probability", "window_sigma")}
    sim.AdvanceTo(t_learn)
    _, tau = _torque_holding(arms, bias_F + load_F)
    est.GetInputPort("actuation").FixValue(ctx, tau)
    sim.AdvanceTo(t_end)
    after = {n: est.GetOutputPort(n).Eval(ctx)[0]
             for n in ("pad_support", "share", "probability",
                       "window_sigma")}
    return before, after


def test_a_model_error_learned_in_free_space_is_not_load(arms):
    # The model's error reads as the robots carrying 6 N that no box
    # puts on the pads; the box's weight comes after the learning.
    bias = _load(6.0 / W)
    bias[3], bias[9] = 1.5, -0.5
    before, after = _learn_then_hold(arms, bias, _load(1.0))
    npt.assert_allclose(before["pad_support"], 0.0, atol=0.02)
    npt.assert_allclose(after["pad_support"], W, rtol=1e-3)
    assert after["probability"] < 1e-9
    # The person carrying it all: the robots' share is 0, not 6 N's.
    _, after = _learn_then_hold(arms, bias, _load(0.0))
    npt.assert_allclose(after["pad_support"], 0.0, atol=0.02)
    assert after["probability"] > 1 - 1e-9
    # Without the learning the same error is 0.41 of the weight.
    _, _, out = _run(arms, bias + _load(0.0))
    npt.assert_allclose(out["pad_support"], 6.0, rtol=1e-3)


def test_the_window_sigma_widens_by_the_link_errors_away_from_where_learned(
        arms):
    est = SupportEstimator(arms.plant, arms.pads, SupportParams(
        weight=W, window=20, window_sigma=0.03, bias_learning_until_s=0.2,
        link_mass_error=0.1, link_com_error_m=0.01), arms=arms)
    ctx = est.CreateDefaultContext()
    x, tau = _torque_holding(arms, _load(1.0))
    for name, value in (("robot_state", x), ("actuation", tau),
                        ("desired_object_state", np.zeros(9)),
                        ("mocap_grab_points", np.zeros(6)),
                        ("mocap_valid", [0.0])):
        est.GetInputPort(name).FixValue(ctx, value)
    sim = Simulator(est, ctx)
    sim.AdvanceTo(0.3)
    # Where it was learned: no noise, no change, sigma_w as calibrated.
    npt.assert_allclose(est.GetOutputPort("window_sigma").Eval(ctx)[0], 0.03,
                        atol=1e-3)
    moved = x.copy()
    moved[1] += 0.1
    moved[8] += 0.1
    est.GetInputPort("robot_state").FixValue(ctx, moved)
    sim.AdvanceTo(0.35)
    assert est.GetOutputPort("window_sigma").Eval(ctx)[0] > 0.033

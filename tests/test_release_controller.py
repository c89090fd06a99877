"""ReleaseController on its own context (FixValue)."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator

from drake_handover.scene.plant import make_arms_plant
from drake_handover.scenario import load_scenario
from drake_handover.systems.release_controller import (OpeningGains,
                                                       ReleaseController)


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("scenarios/takeback.yaml"))


def _system(arms, blend, opening, u1=None):
    rc = ReleaseController(arms.plant, arms.pads)
    ctx = rc.CreateDefaultContext()
    plant = arms.plant
    x = np.concatenate([plant.GetPositions(plant.CreateDefaultContext()),
                        np.zeros(14)])
    rc.GetInputPort("robot_state").FixValue(ctx, x)
    rc.GetInputPort("u_contact").FixValue(
        ctx, np.full(14, 1.0) if u1 is None else u1)
    rc.GetInputPort("blend").FixValue(ctx, [blend])
    rc.GetInputPort("opening").FixValue(ctx, opening)
    return rc, ctx, x


def _update(rc, ctx):
    """Run the periodic update at t = 0 (and nothing else)."""
    Simulator(rc, ctx).AdvanceTo(5e-4)


def test_at_the_latched_pose_the_law_is_gravity_compensation(arms):
    rc, ctx, _ = _system(arms, 0.0, [0.0, 0.0])
    _update(rc, ctx)
    plant = arms.plant
    g = -plant.CalcGravityGeneralizedForces(plant.CreateDefaultContext())
    npt.assert_allclose(rc.GetOutputPort("free_actuation").Eval(ctx), g,
                        atol=1e-9)
    # blend 0: u_contact passes through unchanged.
    npt.assert_array_equal(rc.GetOutputPort("contact_actuation").Eval(ctx),
                           np.full(14, 1.0))


def test_opening_pulls_each_pad_out_along_its_normal(arms):
    rc, ctx, x = _system(arms, 1.0, [0.01, 0.002])
    _update(rc, ctx)
    plant = arms.plant
    pctx = plant.CreateDefaultContext()
    g = -plant.CalcGravityGeneralizedForces(pctx)
    k = OpeningGains().translational_stiffness
    expected = g.copy()
    for f in arms.pads:
        n = f.CalcPoseInWorld(pctx).rotation().matrix()[:, 2]
        J = plant.CalcJacobianSpatialVelocity(
            pctx, JacobianWrtVariable.kV, f, np.zeros(3),
            plant.world_frame(), plant.world_frame())
        w = np.r_[np.zeros(3), k * (-0.01 * n + [0.0, 0.0, 0.002])]
        expected += J.T @ w
    npt.assert_allclose(rc.GetOutputPort("free_actuation").Eval(ctx),
                        expected, atol=1e-8)
    # blend 1: the contact output is the opening law too.
    npt.assert_allclose(rc.GetOutputPort("contact_actuation").Eval(ctx),
                        expected, atol=1e-8)


def test_blend_mixes_u1_and_the_opening_law(arms):
    u1 = np.linspace(-2.0, 2.0, 14)
    rc, ctx, _ = _system(arms, 0.25, [0.0, 0.0], u1=u1)
    _update(rc, ctx)
    u_o = rc.GetOutputPort("free_actuation").Eval(ctx)
    npt.assert_allclose(rc.GetOutputPort("contact_actuation").Eval(ctx),
                        0.75 * u1 + 0.25 * u_o, atol=1e-12)


def test_the_last_joint_is_damped_within_what_1khz_can_apply(arms):
    """The pad's rotational damping would put 4 N m s/rad on link 7
    (I = 0.001 kg m^2): h D / I = 4, a limit cycle; the law applies at most
    discrete_damping's bound."""
    from drake_handover.control.discrete_damping import DAMPING_BOUND
    rc, ctx, x = _system(arms, 0.0, [0.0, 0.0])
    _update(rc, ctx)                         # latch the poses at rest
    moving = x.copy()
    moving[14 + 6] = 1.0                     # the left arm's joint 7
    u = rc.law(moving, *[ctx.get_discrete_state(i).value()
                         for i in (1, 2)], [0.0, 0.0])
    plant = arms.plant
    g = -plant.CalcGravityGeneralizedForces(plant.CreateDefaultContext())
    inertia = 1.0 / np.linalg.inv(plant.CalcMassMatrix(
        plant.CreateDefaultContext()))[6, 6]
    damping = g[6] - u[6]
    assert 0.0 < damping <= DAMPING_BOUND * inertia / 1e-3 + 1e-9

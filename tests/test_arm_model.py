"""ArmModel: the arms' terms at a state, memoised on the state and shared by
the contact controller and the PadWrenchObserver."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pydrake.multibody.tree import JacobianWrtVariable

from drake_handover.control import support
from drake_handover.scene.plant import make_arms_plant
from drake_handover.scenario import load_scenario
from drake_handover.systems.arm_model import ArmModel
from drake_handover.systems.pad_wrench_observer import PadWrenchObserver


@pytest.fixture(scope="module")
def arms():
    return make_arms_plant(load_scenario("scenarios/hold.yaml"))


def _state(arms, seed):
    rng = np.random.default_rng(seed)
    n = arms.plant.num_velocities()
    return np.concatenate([rng.uniform(-1.0, 1.0, n), rng.normal(size=n)])


def test_terms_are_the_plants_and_follow_the_state(arms):
    plant = arms.plant
    model = ArmModel(plant, arms.pads)
    ctx = plant.CreateDefaultContext()
    world = plant.world_frame()
    for seed in (0, 1):
        x = _state(arms, seed)
        t = model.terms(x)
        assert model.terms(x.copy()) is t            # same state: memo
        plant.SetPositionsAndVelocities(ctx, x)
        assert_allclose(t.M, plant.CalcMassMatrix(ctx), atol=1e-12)
        assert_allclose(t.H, plant.CalcBiasTerm(ctx)
                        - plant.CalcGravityGeneralizedForces(ctx),
                        atol=1e-10)
        for i, frame in enumerate(arms.pads):
            J = plant.CalcJacobianSpatialVelocity(
                ctx, JacobianWrtVariable.kV, frame, np.zeros(3), world,
                world)
            assert_allclose(t.J_blk[6 * i:6 * i + 6], J, atol=1e-12)
            X = frame.CalcPoseInWorld(ctx)
            assert_allclose(t.R_WC[i], X.rotation().matrix(), atol=1e-12)
            assert_allclose(t.p_pads[i], X.translation(), atol=1e-12)
        n = plant.num_velocities()
        v = x[n:]
        eps = 1e-6 / np.linalg.norm(v)
        plant.SetPositions(ctx, x[:n] + eps * v)
        assert_allclose(model.coriolis_transpose(x),
                        support.coriolis_transpose_term(
                            t.M, plant.CalcMassMatrix(ctx), eps, v, t.bias),
                        atol=1e-9)
    # At rest C^T v = 0.
    x[plant.num_velocities():] = 0.0
    assert not model.coriolis_transpose(x).any()


def _observer_run(obs, xs, tau, before=None):
    """The observer's pad wrenches after each 1 ms step at the states xs."""
    from pydrake.systems.analysis import Simulator
    ctx = obs.CreateDefaultContext()
    obs.GetInputPort("actuation").FixValue(ctx, tau)
    obs.GetInputPort("controller_status").FixValue(ctx, [1.0, 0, 0, 1.0])
    sim = Simulator(obs, ctx)
    out = []
    for k, x in enumerate(xs):
        obs.GetInputPort("robot_state").FixValue(ctx, x)
        if before is not None:
            before(x)                  # another block asks first
        sim.AdvanceTo(1e-3 * k + 5e-4)     # the update at t = k ms
        out.append(obs.GetOutputPort("pad_wrenches").Eval(ctx).copy())
    return np.array(out)


def test_observer_on_a_shared_model_equals_its_own(arms):
    xs = [_state(arms, s) for s in range(2, 7)]
    tau = np.linspace(-3.0, 3.0, arms.plant.num_velocities())
    own = _observer_run(PadWrenchObserver(arms.plant, arms.pads, 100.0),
                        xs, tau)
    shared = ArmModel(arms.plant, arms.pads)
    got = _observer_run(
        PadWrenchObserver(arms.plant, arms.pads, 100.0, arm_model=shared),
        xs, tau, before=shared.terms)
    assert np.isfinite(own[1:]).all()
    assert_allclose(got, own, rtol=0, atol=0, equal_nan=True)
    with pytest.raises(ValueError, match="arm_model"):
        PadWrenchObserver(arms.plant, arms.pads[::-1], 100.0,
                          arm_model=shared)

"""ArmModel: the arms' terms at a state, memoised on the state and shared by
the contact controller and the PadWrenchObserver."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from pydrake.multibody.tree import JacobianWrtVariable

from drake_handover.control import support
from drake_handover.scene.plant import make_arms_plant
from drake_handover.scenario import load_scenario
from drake_handover.systems.arm_model import ArmModel, ArmTerms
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


def _drake_terms(plant, ctx, frames, q, v):
    world, kV = plant.world_frame(), JacobianWrtVariable.kV
    plant.SetPositions(ctx, q)
    plant.SetVelocities(ctx, v)
    J = np.vstack([plant.CalcJacobianSpatialVelocity(
        ctx, kV, f, np.zeros(3), world, world) for f in frames])
    Jdot_v = np.concatenate([plant.CalcBiasSpatialAcceleration(
        ctx, kV, f, np.zeros(3), world, world).get_coeffs() for f in frames])
    X = np.array([f.CalcPoseInWorld(ctx).GetAsMatrix34() for f in frames])
    return (plant.CalcMassMatrix(ctx), plant.CalcBiasTerm(ctx),
            plant.CalcGravityGeneralizedForces(ctx), J, Jdot_v, X)


def _arms_with(overrides, reflected=None):
    """The controllers' arms plant of hold.yaml with `overrides`, and with
    rotor inertia and gear ratio set on every actuator (reflected: (rotor
    kg m^2, ratio)) before Finalize."""
    from pydrake.multibody.plant import MultibodyPlant
    from drake_handover.scene import plant as scene_plant
    scenario = load_scenario("scenarios/hold.yaml", scenario_text=overrides)
    if reflected is None:
        return make_arms_plant(scenario)
    plant = MultibodyPlant(0.0)
    left, right = scene_plant.add_arms(
        plant, scene_plant.make_parser(plant), scenario)
    rotor, ratio = reflected
    for i, a in enumerate(plant.GetJointActuatorIndices()):
        act = plant.get_joint_actuator(a)
        act.set_default_rotor_inertia(rotor * (1 + i))
        act.set_default_gear_ratio(ratio)
    plant.Finalize()
    return plant, (plant.GetFrameByName("pad_contact", left),
                   plant.GetFrameByName("pad_contact", right))


@pytest.mark.parametrize("case", ["nominal", "tilted_mounts_reflected"])
def test_pinocchio_terms_equal_drakes_at_1e_9(case):
    """control/arm_model.py's Pinocchio model of the plant: M (reflected
    rotor inertias on its diagonal when the actuators have them), C v,
    gravity, the pads' spatial Jacobians, bias accelerations and poses
    (pad_contact's offset on link 7 included), on random states of the
    nominal arms and of arms on tilted mounts with rotor inertias."""
    from drake_handover.control.arm_model import PinocchioArms
    if case == "nominal":
        arms = make_arms_plant(load_scenario("scenarios/hold.yaml"))
        plant, frames = arms.plant, arms.pads
        # The URDF's joints are damped; Drake's M and C v leave it out,
        # and so does the model (checked against them below).
        assert (support_damping(plant) == 0.5).all()
    else:
        plant, frames = _arms_with(
            "{world: {left_arm: {rpy_deg: [10.0, -20.0, 35.0]}, "
            "right_arm: {xyz: [0.1, -0.5, 0.2], "
            "rpy_deg: [-90.0, 5.0, 180.0]}}}",
            reflected=(1e-4, 100.0))
    model = PinocchioArms(plant, frames)
    ctx = plant.CreateDefaultContext()
    n = plant.num_velocities()
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, n)
        v = rng.normal(scale=2.0, size=n)
        got = model.terms(q, v)
        want = _drake_terms(plant, ctx, frames, q, v)
        for a, b in zip(got, want):
            assert_allclose(a, b, rtol=0, atol=1e-9)
        plant.SetPositions(ctx, q)
        assert_allclose(model.mass_matrix(q), plant.CalcMassMatrix(ctx),
                        rtol=0, atol=1e-9)
    if case != "nominal":
        assert model.model.armature.min() > 0.9   # 1e-4 x 100^2 x (1 + i)


def support_damping(plant):
    from drake_handover.systems.support_estimator import joint_damping
    return joint_damping(plant)


def test_the_two_backends_agree(arms):
    pin_model = ArmModel(arms.plant, arms.pads)
    drake_model = ArmModel(arms.plant, arms.pads, backend="drake")
    assert pin_model.backend == "pinocchio"
    for seed in (3, 4):
        x = _state(arms, seed)
        a, b = pin_model.terms(x), drake_model.terms(x)
        for name in ArmTerms.__slots__:
            assert_allclose(getattr(a, name), getattr(b, name), rtol=0,
                            atol=1e-9)
        assert_allclose(pin_model.coriolis_transpose(x),
                        drake_model.coriolis_transpose(x), rtol=0,
                        atol=1e-7)
    with pytest.raises(ValueError, match="backend"):
        ArmModel(arms.plant, arms.pads, backend="mujoco")

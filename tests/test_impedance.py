"""The joint impedance controller of eq. (18) against Drake's
InverseDynamicsController (the oracle), its saturation, and posture holding."""

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from pydrake.math import RigidTransform
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (FixedOffsetFrame, MultibodyForces,
                                   RevoluteJoint, SpatialInertia,
                                   UnitInertia)
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_handover.systems.impedance import (JointImpedanceController,
                                              saturation_counter)

N = 4
AXES = [[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0]]


def make_arm(time_step=0.0, effort_limit=200.0, mass_scale=1.0):
    """A 4-dof spatial arm with off-axis masses (so M, C and g all matter);
    `mass_scale` scales every link's mass (a wrong model)."""
    plant = MultibodyPlant(time_step)
    parent = plant.world_body()
    for i in range(N):
        mass = (2.0 - 0.3 * i) * mass_scale
        inertia = SpatialInertia.MakeFromCentralInertia(
            mass, [0.02, 0.01, 0.25],
            UnitInertia.SolidBox(0.1, 0.12, 0.5) * mass)
        body = plant.AddRigidBody(f"link{i}", inertia)
        X_PF = RigidTransform([0, 0, 0.0 if i == 0 else 0.5])
        F = plant.AddFrame(FixedOffsetFrame(f"F{i}", parent.body_frame(),
                                            X_PF))
        joint = plant.AddJoint(RevoluteJoint(
            f"joint{i}", F, body.body_frame(), AXES[i]))
        plant.AddJointActuator(f"act{i}", joint, effort_limit)
        parent = body
    plant.Finalize()
    return plant


KP = np.array([100.0, 150.0, 200.0, 80.0])
KD = np.array([20.0, 25.0, 28.0, 18.0])


def eval_ports(system, x, xd, a):
    ctx = system.CreateDefaultContext()
    system.GetInputPort("estimated_state").FixValue(ctx, x)
    system.GetInputPort("desired_state").FixValue(ctx, xd)
    system.GetInputPort("desired_acceleration").FixValue(ctx, a)
    return system, ctx


def test_equals_inverse_dynamics_controller_oracle():
    plant = make_arm(effort_limit=1e6)
    ours = JointImpedanceController(plant, KP, KD)
    oracle = InverseDynamicsController(plant, KP, np.zeros(N), KD, True)
    rng = np.random.default_rng(4)
    for _ in range(20):
        x = rng.uniform(-1.5, 1.5, 2 * N)
        xd = rng.uniform(-1.5, 1.5, 2 * N)
        a = rng.uniform(-3, 3, N)
        _, c1 = eval_ports(ours, x, xd, a)
        _, c2 = eval_ports(oracle, x, xd, a)
        tau = ours.GetOutputPort("actuation").Eval(c1)
        tau_oracle = oracle.GetOutputPort("generalized_force").Eval(c2)
        assert_allclose(tau, tau_oracle, rtol=0, atol=1e-9)
        assert ours.GetOutputPort("saturated").Eval(c1)[0] == 0


def test_law_is_eq18_with_explicit_mass_matrix():
    """tau = M (qdd_d - D e_v - K e_q) + C v - tau_g, term by term."""
    plant = make_arm(effort_limit=1e6)
    ours = JointImpedanceController(plant, KP, KD)
    x = np.array([0.3, -0.4, 0.9, 0.2, 0.5, -0.2, 0.1, 0.7])
    xd = np.array([0.1, 0.2, 0.3, -0.4, 0.0, 0.1, -0.3, 0.2])
    a = np.array([0.5, -1.0, 0.2, 0.3])
    _, c = eval_ports(ours, x, xd, a)
    ctx = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(ctx, x)
    M = plant.CalcMassMatrix(ctx)
    H = plant.CalcBiasTerm(ctx) - plant.CalcGravityGeneralizedForces(ctx)
    expected = M @ (a - KD * (x[N:] - xd[N:]) - KP * (x[:N] - xd[:N])) + H
    assert_allclose(ours.GetOutputPort("actuation").Eval(c), expected,
                    atol=1e-9)


def test_command_is_rounded_as_the_formula():
    """Bit for bit: tau = ID(q, qd, qdd_d - D_d (qd - qd_d) - K_d (q - q_d))
    evaluated in numpy with the plant's own inverse dynamics."""
    plant = make_arm(effort_limit=1e6)
    ours = JointImpedanceController(plant, KP, KD)
    ctx = plant.CreateDefaultContext()
    forces = MultibodyForces(plant)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = rng.uniform(-1.5, 1.5, 2 * N)
        xd = x + rng.normal(0.0, 0.1, 2 * N)
        a = rng.uniform(-3, 3, N)
        _, c = eval_ports(ours, x, xd, a)
        vd_cmd = a - KD * (x[N:] - xd[N:]) - KP * (x[:N] - xd[:N])
        plant.SetPositionsAndVelocities(ctx, x)
        plant.CalcForceElementsContribution(ctx, forces)
        assert_array_equal(ours.GetOutputPort("actuation").Eval(c),
                           plant.CalcInverseDynamics(ctx, vd_cmd, forces))


def test_saturates_at_effort_limits_and_counts():
    plant = make_arm(effort_limit=5.0)
    ours = JointImpedanceController(plant, KP, KD)
    assert_array_equal(ours.effort_limits, np.full(N, 5.0))
    x = np.zeros(2 * N)
    xd = np.concatenate([[0.0, 2.0, 0.0, 0.0], np.zeros(N)])  # far target
    _, c = eval_ports(ours, x, xd, np.zeros(N))
    tau = ours.GetOutputPort("actuation").Eval(c)
    assert np.all(np.abs(tau) <= 5.0 + 1e-12)
    assert abs(tau[1]) == pytest.approx(5.0)
    assert ours.GetOutputPort("saturated").Eval(c)[0] >= 1
    # An explicit limit vector overrides the plant's.
    loose = JointImpedanceController(plant, KP, KD,
                                     effort_limits=[1e4] * N)
    _, c = eval_ports(loose, x, xd, np.zeros(N))
    assert loose.GetOutputPort("saturated").Eval(c)[0] == 0
    assert abs(loose.GetOutputPort("actuation").Eval(c)[1]) > 5.0


def test_saturation_counter_counts_the_entries_a_clip_changes():
    limits = np.array([1.0, 2.0, 3.0, np.inf])
    counter = saturation_counter(limits)
    ctx = counter.CreateDefaultContext()

    def count(u):
        counter.get_input_port().FixValue(ctx, np.asarray(u, float))
        return counter.get_output_port().Eval(ctx)[0]

    assert count([0.5, -2.0, 3.5, 1e9]) == 1       # |u| = limit: not clipped
    assert count([-1.5, 2.5, -3.5, -1e300]) == 3
    assert count(np.zeros(4)) == 0
    rng = np.random.default_rng(5)
    for _ in range(50):
        u = rng.normal(0.0, 3.0, 4)
        assert count(u) == np.count_nonzero(np.abs(u) > limits)


def test_adds_no_state():
    """The law is stateless: no continuous state (which would make the
    simulator integrate the whole diagram between the plant's steps, as
    InverseDynamicsController's PID integral does) and no discrete one."""
    ours = JointImpedanceController(make_arm(), KP, KD)
    ctx = ours.CreateDefaultContext()
    assert ctx.num_continuous_states() == 0
    assert ctx.num_discrete_state_groups() == 0
    assert ctx.num_abstract_states() == 0


def test_bad_gains_are_rejected():
    plant = make_arm()
    with pytest.raises(ValueError, match="stiffness"):
        JointImpedanceController(plant, [1.0, 2.0], KD)
    with pytest.raises(ValueError, match="damping"):
        JointImpedanceController(plant, KP, -1.0)


def _settled(mass_scale=1.0, integral_gain=None, duration=2.0):
    """(q, v) after `duration` s of the controller holding q_d on a
    discrete (1 kHz) simulated arm `mass_scale` times as heavy as its
    model, from a perturbed start; and q_d."""
    sim_plant = make_arm(time_step=0.001, effort_limit=300.0,
                         mass_scale=mass_scale)
    ctrl_plant = make_arm(effort_limit=300.0)
    builder = DiagramBuilder()
    builder.AddSystem(sim_plant)
    ctrl = builder.AddSystem(JointImpedanceController(
        ctrl_plant, KP, KD, integral_gain=integral_gain))
    q_d = np.array([0.4, 0.6, -0.8, 0.3])
    xd = builder.AddSystem(ConstantVectorSource(np.concatenate(
        [q_d, np.zeros(N)])))
    a0 = builder.AddSystem(ConstantVectorSource(np.zeros(N)))
    builder.Connect(sim_plant.get_state_output_port(),
                    ctrl.GetInputPort("estimated_state"))
    builder.Connect(xd.get_output_port(), ctrl.GetInputPort("desired_state"))
    builder.Connect(a0.get_output_port(),
                    ctrl.GetInputPort("desired_acceleration"))
    builder.Connect(ctrl.GetOutputPort("actuation"),
                    sim_plant.get_actuation_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    pctx = sim_plant.GetMyMutableContextFromRoot(sim.get_mutable_context())
    sim_plant.SetPositions(pctx, q_d + np.array([0.2, -0.15, 0.1, -0.2]))
    sim.AdvanceTo(duration)
    return (sim_plant.GetPositions(pctx), sim_plant.GetVelocities(pctx),
            q_d)


def test_holds_a_posture_under_gravity():
    """Controller in closed loop with a discrete (1 kHz) simulated arm: from
    a perturbed start it settles on the commanded posture."""
    q, v, q_d = _settled()
    assert_allclose(q, q_d, atol=1e-3)
    assert_allclose(v, 0.0, atol=1e-3)


def test_integral_action_removes_the_offset_of_a_wrong_model():
    """On an arm 15 % heavier than the controller's model, eq. (18) sags
    (the model's gravity is short); the integral action removes that."""
    q, _, q_d = _settled(mass_scale=1.15)
    assert np.max(np.abs(q - q_d)) > 5e-3
    q, v, q_d = _settled(mass_scale=1.15, integral_gain=0.25 * KP * KD,
                         duration=8.0)
    assert_allclose(q, q_d, atol=1e-3)
    assert_allclose(v, 0.0, atol=1e-3)
    # Off by default: eq. (18) as printed, stateless.
    ctx = JointImpedanceController(make_arm(), KP, KD,
                                   integral_gain=0.0).CreateDefaultContext()
    assert ctx.num_discrete_state_groups() == 0


def test_gains_from_scenario_are_tiled_over_both_arms():
    from drake_handover.scenario import ImpedanceConfig
    from drake_handover.systems.impedance import make_impedance_controller
    plant = make_arm(effort_limit=1e6)
    cfg = ImpedanceConfig(stiffness=[100.0, 150.0], damping=[20.0, 25.0])
    ours = make_impedance_controller(plant, cfg)
    oracle = InverseDynamicsController(plant, np.tile([100.0, 150.0], 2),
                                       np.zeros(N), np.tile([20.0, 25.0], 2),
                                       True)
    x = np.linspace(-1, 1, 2 * N)
    xd = np.linspace(1, -0.5, 2 * N)
    _, c1 = eval_ports(ours, x, xd, np.ones(N))
    _, c2 = eval_ports(oracle, x, xd, np.ones(N))
    assert_allclose(ours.GetOutputPort("actuation").Eval(c1),
                    oracle.GetOutputPort("generalized_force").Eval(c2),
                    atol=1e-9)

"""The contact controller LeafSystem on its own context (FixValue + one
periodic update), at the hold scenario's grasp posture."""

import copy
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import grasp_oracle as grasp
from drake_handover.control import contact_law

from drake_handover.control import grasp_qp
from drake_handover.chains.numerics import grasp_posture
from drake_handover.scenario import load_scenario
from drake_handover.systems.projected_inverse_dynamics import (
    ProjectedInverseDynamics, controller_params)
from drake_handover.scene.plant import make_arms_plant

N = 14
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def setup():
    scenario = load_scenario(SCENARIOS / "hold.yaml")
    q = grasp_posture(scenario, scenario.world.box_xyz, 0.0)
    sc = copy.deepcopy(scenario)
    sc.world.left_arm.q0 = list(q[:7])
    sc.world.right_arm.q0 = list(q[7:])
    arms = make_arms_plant(sc)
    return sc, arms, q


def _desire_pads_midpoint(ctrl, context, arms, q):
    """The desired object position: the pads' midpoint at q, at rest (the
    IK's 0.1 mm tolerance would otherwise be a 0.15 N spring force)."""
    plant_context = arms.plant.CreateDefaultContext()
    arms.plant.SetPositions(plant_context, q)
    p_mid = np.mean([f.CalcPoseInWorld(plant_context).translation()
                     for f in arms.pads], axis=0)
    ctrl.GetInputPort("desired_object_state").FixValue(
        context, np.concatenate([p_mid, np.zeros(6)]))


def _step(sc, arms, q, t=1.0, start_time=0.5, mass=None, mu=None,
          effort_limits=None, v=None, mode=None):
    g = copy.deepcopy(sc.grasp)
    if mu is not None:
        g.friction = mu
    w = copy.deepcopy(sc.world)
    if mass is not None:
        w.box_mass = mass
    ctrl = ProjectedInverseDynamics(
        arms.plant, arms.pads, controller_params(g, w, start_time=start_time),
        effort_limits=effort_limits)
    context = ctrl.CreateDefaultContext()
    context.SetTime(t)
    x = np.concatenate([q, np.zeros(N) if v is None else v])
    ctrl.GetInputPort("robot_state").FixValue(context, x)
    _desire_pads_midpoint(ctrl, context, arms, q)
    if mode is not None:
        ctrl.GetInputPort("contact_mode").FixValue(context, [mode])
    state = ctrl.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(state)
    out = {name: ctrl.GetOutputPort(name).Eval(context).copy()
           for name in ("actuation", "predicted_wrenches", "qp_status",
                        "object_pose_error")}
    return ctrl, out


def test_inactive_before_start_time(setup):
    sc, arms, q = setup
    _, out = _step(sc, arms, q, t=0.2, start_time=0.5)
    assert_allclose(out["actuation"], 0.0)
    assert out["qp_status"][3] == 0.0


def test_static_hold_torque_produces_the_predicted_wrenches(setup):
    """At rest at the desired pose, the torque sent holds the arms and the
    box: the pad wrenches it implies in statics (tau - H = J^T F, the
    arms' own equation) are the QP's predicted ones, they lift the box's
    weight, and they lie in every cone of eq. (27)."""
    sc, arms, q = setup
    ctrl, out = _step(sc, arms, q)
    status = out["qp_status"]
    assert status[0] == 1.0 and status[1] == 0.0 and status[3] == 1.0
    tau = out["actuation"]
    assert np.all(np.isfinite(tau))
    x = np.concatenate([q, np.zeros(N)])
    M, H, J_blk, _, R, p = ctrl._kinematics(x)
    F = np.linalg.lstsq(J_blk.T, tau - H, rcond=None)[0]
    assert_allclose(J_blk.T @ F, tau - H, atol=1e-6)
    local = contact_law.to_pad_frames(F, R)
    assert_allclose(local, out["predicted_wrenches"], atol=1e-6)
    G = grasp.grasp_matrix(p, p.mean(axis=0))
    W = G @ F
    assert_allclose(W[3:], [0, 0, sc.world.box_mass * 9.81], atol=1e-6)
    limits = controller_params(sc.grasp, sc.world).pad_limits
    for i in range(2):
        assert grasp_qp.cone_violation(local[6 * i:6 * i + 6], limits[i]) < 1e-6


def _squeeze(out):
    return out["predicted_wrenches"][[5, 11]]


def test_minimal_squeeze_follows_weight_and_friction(setup):
    sc, arms, q = setup
    margin = sc.grasp.friction_margin
    _, base = _step(sc, arms, q, mu=1.0)
    _, heavy = _step(sc, arms, q, mu=1.0, mass=3.0)
    _, slippery = _step(sc, arms, q, mu=0.5)
    # Each pad holds half the weight on the (margin * mu) cone.
    expected = sc.world.box_mass * 9.81 / 2 / (margin * 1.0)
    assert_allclose(_squeeze(base), expected, rtol=0.03)
    assert np.all(_squeeze(heavy) > 1.9 * _squeeze(base))
    assert_allclose(_squeeze(slippery) / _squeeze(base), 2.0, rtol=0.05)


def test_saturation_is_clipped_and_counted(setup):
    sc, arms, q = setup
    limits = np.full(N, 5.0)
    _, out = _step(sc, arms, q, effort_limits=limits)
    assert np.all(np.abs(out["actuation"]) <= 5.0 + 1e-12)
    assert out["qp_status"][2] == 1.0


def test_pose_error_is_reported(setup):
    sc, arms, q = setup
    _, out = _step(sc, arms, q)
    # The desired pose is where the pads' midpoint is.
    assert_allclose(out["object_pose_error"], 0.0, atol=1e-9)


def test_contact_mode_input_overrides_start_time(setup):
    sc, arms, q = setup
    # Free mode before start_time: the law is computed (ready for the
    # switch) but the controller is not active.
    _, free = _step(sc, arms, q, t=0.2, start_time=0.5, mode=0.0)
    assert free["qp_status"][3] == 0.0
    assert np.all(np.isfinite(free["actuation"]))
    assert np.any(free["actuation"] != 0.0)
    _, on = _step(sc, arms, q, t=0.2, start_time=0.5, mode=1.0)
    assert on["qp_status"][3] == 1.0
    assert_allclose(on["actuation"], free["actuation"], atol=1e-9)


def _ticking(sc, arms, q, qp_period, **kwargs):
    """A contact-mode controller whose state carries over between ticks."""
    params = controller_params(sc.grasp, sc.world)
    params.qp_period_s = qp_period
    ctrl = ProjectedInverseDynamics(arms.plant, arms.pads, params, **kwargs)
    context = ctrl.CreateDefaultContext()
    _desire_pads_midpoint(ctrl, context, arms, q)
    ctrl.GetInputPort("contact_mode").FixValue(context, [1.0])
    x_port = ctrl.GetInputPort("robot_state")

    def tick(t, v):
        context.SetTime(t)
        x_port.FixValue(context, np.concatenate([q, v]))
        context.SetDiscreteState(
            ctrl.EvalUniquePeriodicDiscreteUpdate(context))
        return (ctrl.last_u1c(context),
                ctrl.GetOutputPort("actuation").Eval(context).copy())

    return ctrl, context, tick


def test_qp_period_holds_u1c_between_solves(setup):
    """With a 3 ms QP period, u1c is solved on the first active tick and
    3 ms later, and held in between, while the law (25) runs every tick."""
    sc, arms, q = setup
    rng = np.random.default_rng(0)
    v1 = 0.05 * rng.standard_normal(N)
    _, _, tick = _ticking(sc, arms, q, qp_period=0.003)
    u_0, _ = tick(1.000, np.zeros(N))
    u_1, tau_1 = tick(1.001, v1)
    assert_allclose(u_1, u_0, atol=0.0)
    # The 1 ms QP solves again at the new velocity: a different u1c.
    _, _, tick_every = _ticking(sc, arms, q, qp_period=0.001)
    tick_every(1.000, np.zeros(N))
    u_every, _ = tick_every(1.001, v1)
    assert np.max(np.abs(u_every - u_0)) > 1e-6
    # The torque of the held tick is the law's at that velocity (the
    # damping responds at once).
    _, tau_0 = tick(1.002, np.zeros(N))
    assert np.max(np.abs(tau_1 - tau_0)) > 1e-3
    u_3, _ = tick(1.003, v1)
    assert_allclose(u_3, u_every, atol=1e-6)


def test_armed_values_gate_the_idle_work(setup):
    """With armed_values, only those `armed` values arm the controller."""
    sc, arms, q = setup
    ctrl, context, tick = _ticking(sc, arms, q, qp_period=0.001,
                                   armed_input=True, armed_values=(1, 2))
    ctrl.GetInputPort("contact_mode").FixValue(context, [0.0])
    armed = ctrl.GetInputPort("armed")
    armed.FixValue(context, [3.0])
    _, tau = tick(1.0, np.zeros(N))
    assert_allclose(tau, 0.0)
    armed.FixValue(context, [2.0])
    _, tau = tick(1.001, np.zeros(N))
    assert np.any(tau != 0.0)


def _step_measured(sc, arms, q, mass_in, prior=1.5, floor=None):
    """One tick with the `object_mass` input at mass_in (the measured
    mass) and the prior `prior` in the parameters."""
    g = copy.deepcopy(sc.grasp)
    g.friction, g.object_mass, g.friction_floor = 1.0, prior, floor
    ctrl = ProjectedInverseDynamics(
        arms.plant, arms.pads, controller_params(g, sc.world, start_time=0.5),
        mass_input=True)
    context = ctrl.CreateDefaultContext()
    context.SetTime(1.0)
    ctrl.GetInputPort("robot_state").FixValue(
        context, np.concatenate([q, np.zeros(N)]))
    _desire_pads_midpoint(ctrl, context, arms, q)
    ctrl.GetInputPort("object_mass").FixValue(context, [mass_in])
    context.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(context))
    return {name: ctrl.GetOutputPort(name).Eval(context).copy()
            for name in ("actuation", "predicted_wrenches")}


def test_the_measured_mass_input_is_the_law_s_object_mass(setup):
    sc, arms, q = setup
    # Measured 3 kg on a 1.5 kg prior: the law of a 3 kg box (its weight
    # compensated, its squeeze), not the prior's.
    _, told = _step(sc, arms, q, mu=1.0, mass=3.0)
    measured = _step_measured(sc, arms, q, 3.0)
    assert_allclose(measured["actuation"], told["actuation"], atol=1e-6)
    assert_allclose(_squeeze(measured), _squeeze(told), rtol=1e-6)


def test_the_friction_floor_squeezes_for_the_least_friction(setup):
    sc, arms, q = setup
    margin = sc.grasp.friction_margin
    # 1.5 kg with a floor of 0.4: f_min = m g / (2 margin 0.4) per pad.
    out = _step_measured(sc, arms, q, 1.5, floor=0.4)
    assert_allclose(_squeeze(out), 1.5 * 9.81 / (2 * margin * 0.4),
                    rtol=0.03)
    # 6 kg: capped at 0.9 f_max.
    out = _step_measured(sc, arms, q, 6.0, floor=0.4)
    assert_allclose(_squeeze(out), 0.9 * sc.grasp.max_normal_force,
                    rtol=0.03)

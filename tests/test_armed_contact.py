"""The contact controller's optional `armed` input, on its own context
(FixValue + periodic updates), at the hold scenario's grasp posture: idle
(zero torque, state untouched) while neither armed nor in contact; once
armed, exactly the un-armed controller."""

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from drake_handover.systems.projected_inverse_dynamics import (
    ProjectedInverseDynamics, controller_params)

# The contact controller's tests' fixture: the hold scenario's grasp.
from test_projected_inverse_dynamics import setup  # noqa: F401

N = 14


@pytest.fixture(scope="module")
def at_rest(setup):
    """(scenario, arms, state at rest at the grasp, the pads' midpoint)."""
    sc, arms, q = setup
    ctx = arms.plant.CreateDefaultContext()
    arms.plant.SetPositions(ctx, q)
    p_mid = np.mean([f.CalcPoseInWorld(ctx).translation()
                     for f in arms.pads], axis=0)
    return sc, arms, np.concatenate([q, np.zeros(N)]), p_mid


def _controller(at_rest, armed_input):
    sc, arms, x, p_mid = at_rest
    ctrl = ProjectedInverseDynamics(
        arms.plant, arms.pads, controller_params(sc.grasp, sc.world),
        armed_input=armed_input)
    ctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("robot_state").FixValue(ctx, x)
    ctrl.GetInputPort("desired_object_state").FixValue(
        ctx, np.concatenate([p_mid + [0.0, 0.0, 0.01], np.zeros(6)]))
    return ctrl, ctx


def _tick(ctrl, ctx, mode, armed=None):
    """One periodic update with these inputs; the outputs after it."""
    ctrl.GetInputPort("contact_mode").FixValue(ctx, [mode])
    if armed is not None:
        ctrl.GetInputPort("armed").FixValue(ctx, [armed])
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    ctx.SetTime(ctx.get_time() + 0.001)
    return {name: ctrl.GetOutputPort(name).Eval(ctx).copy()
            for name in ("actuation", "predicted_wrenches", "qp_status",
                         "object_pose_error")}


def test_only_the_armed_variant_has_the_port(at_rest):
    plain, _ = _controller(at_rest, armed_input=False)
    armed, _ = _controller(at_rest, armed_input=True)
    assert not plain.HasInputPort("armed")
    assert armed.HasInputPort("armed")
    assert armed.GetInputPort("armed").size() == 1
    assert [armed.get_input_port(i).get_name()
            for i in range(armed.num_input_ports())] == [
        "robot_state", "desired_object_state", "contact_mode", "armed",
        # hold.yaml's grasp.grip_load_coupling (grip_load.py):
        "observed_pad_wrenches"]


def test_idle_while_not_armed_and_free(at_rest):
    ctrl, ctx = _controller(at_rest, armed_input=True)
    before = ctx.get_discrete_state().Clone()
    for _ in range(3):
        out = _tick(ctrl, ctx, mode=0.0, armed=0.0)
        assert_array_equal(out["actuation"], np.zeros(N))
        assert_array_equal(out["qp_status"], np.zeros(4))
    # Nothing but the (already zero) torque is touched.
    for i in range(before.num_groups()):
        assert_array_equal(ctx.get_discrete_state(i).value(),
                           before.get_vector(i).value())


def test_armed_is_the_unarmed_controller_exactly(at_rest):
    plain, pctx = _controller(at_rest, armed_input=False)
    armed, actx = _controller(at_rest, armed_input=True)
    # Free but armed (closing), then contact, then armed dropped while in
    # contact (stays on: it is active), then free and disarmed again.
    for mode, arm in ((0.0, 1.0), (0.0, 1.0), (1.0, 1.0), (1.0, 0.0),
                      (1.0, 0.0)):
        expect = _tick(plain, pctx, mode)
        got = _tick(armed, actx, mode, arm)
        for name in expect:
            assert_array_equal(got[name], expect[name], err_msg=name)
    assert got["qp_status"][3] == 1.0
    assert np.any(got["actuation"] != 0.0)
    # Free and disarmed after contact: the first such tick still runs the
    # law (it is active), which de-activates it; the next one is idle and
    # zeroes the torque.
    expect = _tick(plain, pctx, 0.0)
    got = _tick(armed, actx, 0.0, 0.0)
    assert_array_equal(got["actuation"], expect["actuation"])
    assert got["qp_status"][3] == 0.0
    got = _tick(armed, actx, 0.0, 0.0)
    assert_array_equal(got["actuation"], np.zeros(N))


def test_contact_without_arming_runs_the_law(at_rest):
    plain, pctx = _controller(at_rest, armed_input=False)
    armed, actx = _controller(at_rest, armed_input=True)
    expect = _tick(plain, pctx, 1.0)
    got = _tick(armed, actx, 1.0, 0.0)
    assert_array_equal(got["actuation"], expect["actuation"])
    assert got["qp_status"][3] == 1.0

"""The carried load, measured (drake_handover/control/carried_load.py) and its
LeafSystem (CarriedLoadEstimator), on FixValue inputs: the estimate
converges to the box's mass once nobody else holds it, a box a hand still
holds is never declared let go, and the carry capacity follows the torque
limits."""

import math

import numpy as np
import pytest

from pydrake.systems.analysis import Simulator

from drake_handover.control import carried_load
from drake_handover.systems.carried_load_estimator import (
    CarriedLoadEstimator, CarriedLoadParams)

G = carried_load.G


def test_measured_mass_is_the_support_over_g_plus_the_acceleration():
    assert carried_load.measured_mass(3.0 * G, 0.0) == pytest.approx(3.0)
    assert carried_load.measured_mass(3.0 * (G + 0.5), 0.5) == \
        pytest.approx(3.0)
    assert math.isnan(carried_load.measured_mass(math.nan, 0.0))


def test_mass_step_low_passes_and_clips():
    assert carried_load.mass_step(1.0, 2.0, 0.001, 0.1, 10.0) == \
        pytest.approx(1.01)
    assert carried_load.mass_step(0.001, -5.0, 0.001, 0.001, 10.0) == 0.0
    assert carried_load.mass_step(9.9, 50.0, 0.001, 0.001, 10.0) == 10.0
    assert carried_load.mass_step(1.0, math.nan, 0.001, 0.1, 10.0) == 1.0


def test_release_test_decides_only_on_a_rise():
    # 2 mm: too little rise to say anything.
    assert carried_load.release_test(0.0, 0.002, 300.0, 0.004) is None
    # A hand's spring (2000 N/m) over 6 mm: 12 N more load: held.
    assert carried_load.release_test(12.0, 0.006, 300.0, 0.004) is False
    # The same load at any height: let go.
    assert carried_load.release_test(0.3, 0.006, 300.0, 0.004) is True
    assert carried_load.release_test(math.nan, 0.006, 300.0, 0.004) is None


def test_payload_capacity_is_the_first_joint_at_its_limit():
    # One joint, one pad: the pad's force per kg is g (1/2 up + n / (2 mu))
    # with n along x; J^T picks x and z with lever arms 0.5 and 1.0 m.
    J = np.array([[0.5], [0.0], [1.0]])
    n = np.array([1.0, 0.0, 0.0])
    mu = 0.5
    per_kg = G * (0.5 * 1.0 + 0.5 * 1.0 / (2 * mu))     # J^T f / m
    cap = carried_load.payload_capacity(np.array([-10.0]), [J], [n],
                                        np.array([100.0]), mu, 1e6)
    assert cap == pytest.approx((100.0 - 10.0) / per_kg)
    # The squeeze's own limit: N = m g / (2 mu) <= f_max.
    cap = carried_load.payload_capacity(np.array([0.0]), [J], [n],
                                        np.array([1e6]), mu, 50.0)
    assert cap == pytest.approx(2 * mu * 50.0 / G)


PARAMS = CarriedLoadParams(prior_mass=1.5, max_mass=9.0)


def _run(support, height, rise_speed, seconds, sim=None):
    """Step the estimator 1 ms at a time with S = support(t), the box at
    height(t) and the reference rising at rise_speed; returns (system,
    context, simulator)."""
    if sim is None:
        est = CarriedLoadEstimator(PARAMS)
        ctx = est.CreateDefaultContext()
        sim = Simulator(est, ctx)
        sim.Initialize()
    est, ctx = sim.get_system(), sim.get_context()
    t0 = ctx.get_time()
    for k in range(int(round(seconds / 0.001))):
        t = t0 + k * 0.001
        F = np.zeros(12)
        F[5] = F[11] = 0.5 * support(t)
        z = height(t)
        est.GetInputPort("observed_pad_wrenches").FixValue(ctx, F)
        est.GetInputPort("desired_object_state").FixValue(
            ctx, [0, 0, z, 0, 0, rise_speed, 0, 0, 0])
        est.GetInputPort("pad_positions").FixValue(
            ctx, [0, 0.2, z, 0, -0.2, z])
        sim.AdvanceTo(t + 0.001)
    return est, ctx, sim


def _out(est, ctx, name):
    return est.GetOutputPort(name).Eval(ctx)[0]


def test_without_an_observation_the_mass_is_the_prior():
    est = CarriedLoadEstimator(PARAMS)
    ctx = est.CreateDefaultContext()
    est.GetInputPort("observed_pad_wrenches").FixValue(ctx, np.full(12,
                                                                   np.nan))
    est.GetInputPort("desired_object_state").FixValue(ctx, np.zeros(9))
    est.GetInputPort("pad_positions").FixValue(ctx, np.zeros(6))
    assert _out(est, ctx, "object_mass") == 1.5
    assert _out(est, ctx, "load_carried") == 0.0


def test_a_box_carried_alone_is_measured_let_go_and_its_mass_held():
    m = 4.5
    # Rising 4 cm/s with the box's weight on the pads at every height.
    est, ctx, sim = _run(lambda t: m * G, lambda t: 0.7 + 0.04 * t, 0.04,
                         1.0)
    assert _out(est, ctx, "load_carried") == 1.0
    assert _out(est, ctx, "object_mass") == pytest.approx(m, rel=0.04)
    held = _out(est, ctx, "object_mass")
    # Once carried, the estimate is held: the table taking the load does
    # not make the box lighter for the controller.
    est, ctx, sim = _run(lambda t: 0.2 * m * G, lambda t: 0.74, 0.0, 0.3,
                         sim)
    assert _out(est, ctx, "object_mass") == held
    assert _out(est, ctx, "load_carried") == 1.0


def test_a_box_a_hand_still_holds_is_never_let_go():
    # The load follows the lift like a 2000 N/m spring (the person's hand),
    # plus 20 % of that as sway: never let go, the mass keeps following.
    def support(t):
        return 2000.0 * 0.04 * t + 0.2 * 2000.0 * 0.005 * math.sin(
            2 * math.pi * 0.4 * t)
    est, ctx, _ = _run(support, lambda t: 0.7 + 0.04 * t, 0.04, 1.0)
    assert _out(est, ctx, "load_carried") == 0.0
    assert est.GetOutputPort("estimate").Eval(ctx)[3] == 0.0
    # (m_hat lags the ramp by its time constant, 0.1 s.)
    assert _out(est, ctx, "object_mass") == pytest.approx(
        support(0.9) / G, rel=0.1)


def test_a_box_at_rest_says_nothing_about_who_holds_it():
    # The reference does not rise: no decision, whatever the load does.
    est, ctx, _ = _run(lambda t: 3.0 * G, lambda t: 0.7 - 0.01 * t, 0.0,
                       1.0)
    assert _out(est, ctx, "load_carried") == 0.0
    assert math.isnan(est.GetOutputPort("estimate").Eval(ctx)[5])

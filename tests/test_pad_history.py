"""Time alignment (issue 10, item 1): PadHistory delays the pads' FK by the
mocap's latency, so a carried box keeps the relative vector near zero."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import DiscreteTimeDelay, VectorLogSink
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.systems.confidence_estimator import ConfidenceEstimator
from drake_handover.systems.pad_confidence_estimator import (
    PadConfidenceEstimator)
from drake_handover.systems.pad_history import PadHistory

PERIOD = 1.0 / 240.0
SPEED = 0.2          # m/s, the carry


def _ramp(duration=1.0):
    """Both pads (6) moving along x at SPEED (a carried box)."""
    p0 = np.array([0.5, 0.2, 1.0, 0.5, -0.2, 1.0])
    v = np.array([SPEED, 0, 0, SPEED, 0, 0])
    return PiecewisePolynomial.FirstOrderHold(
        [0.0, duration], np.column_stack([p0, p0 + v * duration]))


def _step(system, context, u):
    system.get_input_port().FixValue(context, u)
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.get_mutable_discrete_state().SetFrom(update)


def test_whole_periods_are_a_pure_delay():
    h = PadHistory(2, PERIOD, 3 * PERIOD)
    c = h.CreateDefaultContext()
    assert h.slots == 5
    for k in range(8):
        _step(h, c, [k, -k])
        npt.assert_allclose(h.get_output_port().Eval(c),
                            [max(k - 3, 0), -max(k - 3, 0)])


def test_fractional_delay_interpolates_between_ticks():
    h = PadHistory(1, 0.01, 0.025)
    c = h.CreateDefaultContext()
    for k in range(6):
        _step(h, c, [10.0 * k])
    # Newest sample k = 5 (50), delayed 2.5 ticks: 25.
    npt.assert_allclose(h.get_output_port().Eval(c), [25.0])


@pytest.mark.parametrize("bad", [dict(size=0), dict(period=0.0),
                                 dict(delay=-1.0)])
def test_bad_parameters(bad):
    kw = dict(size=3, period=0.01, delay=0.0)
    kw.update(bad)
    with pytest.raises(ValueError):
        PadHistory(**kw)


def _carry(latency_s, assumed_s, per_pad=True, duration=0.6):
    """A small diagram: true pads = true grab points moving at SPEED; the
    'mocap' is a DiscreteTimeDelay of L whole periods (the Mocap system's
    documented semantics); the pads pass through a PadHistory of the
    assumed latency (None: none).  Returns the logged mean_relative and
    probability (after the window is full)."""
    L = int(round(latency_s / PERIOD))
    b = DiagramBuilder()
    src = b.AddSystem(TrajectorySource(_ramp()))
    if L:
        mocap = b.AddSystem(DiscreteTimeDelay(PERIOD, L, 6))
    else:
        from pydrake.systems.primitives import ZeroOrderHold
        mocap = b.AddSystem(ZeroOrderHold(PERIOD, 6))
    b.Connect(src.get_output_port(), mocap.get_input_port())
    if per_pad:
        params = ConfidenceParams(window=15, dim=3, delta=0.0035,
                                  noise_std=0.001)
        est = b.AddSystem(PadConfidenceEstimator(params, PERIOD))
        valid = np.ones(2)
    else:
        params = ConfidenceParams(window=15, dim=6, delta=0.005,
                                  noise_std=0.001)
        est = b.AddSystem(ConfidenceEstimator(params, PERIOD))
        valid = np.ones(1)
    pads = src.get_output_port()
    if assumed_s is not None:
        hist = b.AddSystem(PadHistory(6, PERIOD, assumed_s))
        b.Connect(pads, hist.get_input_port())
        pads = hist.get_output_port()
    b.Connect(pads, est.GetInputPort("system_state"))
    b.Connect(mocap.get_output_port(), est.GetInputPort("agent_state"))
    from pydrake.systems.primitives import ConstantVectorSource
    ok = b.AddSystem(ConstantVectorSource(valid))
    b.Connect(ok.get_output_port(), est.GetInputPort("valid"))
    log_m = b.AddSystem(VectorLogSink(6, PERIOD))
    log_p = b.AddSystem(VectorLogSink(1, PERIOD))
    b.Connect(est.GetOutputPort("mean_relative"), log_m.get_input_port())
    b.Connect(est.GetOutputPort("probability"), log_p.get_input_port())
    d = b.Build()
    sim = Simulator(d)
    sim.AdvanceTo(duration)
    ctx = sim.get_context()
    m = log_m.FindLog(ctx).data()
    p = log_p.FindLog(ctx).data()
    start = 15 + L + 5
    return m[:, start:], p[0, start:]


@pytest.mark.parametrize("latency_s", [0.0, 0.02, 0.05, 0.1])
def test_carried_box_keeps_the_relative_vector_near_zero(latency_s):
    # 0.1 s (24 samples) is a latency larger than the window (15).
    L = round(latency_s / PERIOD)
    mean, p = _carry(latency_s, L * PERIOD)
    assert np.abs(mean).max() < 1e-9
    assert p.min() > 0.999


def test_without_alignment_the_carry_opens_a_gap():
    # Compared with the pads now, a 20 ms old sample lags by speed x
    # (latency + one period): 5 mm, and P collapses.
    L = round(0.02 / PERIOD)
    mean, p = _carry(0.02, None)
    npt.assert_allclose(mean[0], SPEED * (L + 1) * PERIOD, rtol=1e-6)
    assert p.max() < 0.01
    mean6, p6 = _carry(0.02, None, per_pad=False)
    assert p6.max() < 0.01


def test_miscalibrated_latency_leaves_speed_times_the_error():
    L = round(0.02 / PERIOD)
    mean, _ = _carry(0.02, L * PERIOD - 0.005)
    npt.assert_allclose(mean[0], SPEED * 0.005, rtol=1e-6, atol=1e-12)

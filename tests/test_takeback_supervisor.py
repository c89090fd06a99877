"""TakebackSupervisor on its own context (FixValue)."""

import numpy as np
import numpy.testing as npt

from pydrake.systems.analysis import Simulator

from drake_handover.systems.takeback_supervisor import TakebackSupervisor
from drake_handover.planning.takeback_phases import Phase, TakebackPhaseParams


def _system(**kw):
    sup = TakebackSupervisor(TakebackPhaseParams(switch_time_s=0.01,
                                                 squeeze_ramp_s=0.02, **kw))
    ctx = sup.CreateDefaultContext()
    values = dict(support_probability=[0.0], support_share=[1.0],
                  engaged=[0.0], mode=[1.0], pad_probabilities=[1.0, 1.0])
    for name, v in values.items():
        sup.GetInputPort(name).FixValue(ctx, v)
    return sup, ctx, Simulator(sup, ctx)


def test_hold_release_and_retreat():
    sup, ctx, sim = _system()
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.WAIT
    sim.AdvanceTo(0.02)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.HOLD
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 1.0
    assert np.isnan(sup.GetOutputPort("release_time").Eval(ctx)[0])
    sup.GetInputPort("support_probability").FixValue(ctx, [0.999])
    sim.AdvanceTo(0.03)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.RELEASE
    t_rel = sup.release_time(ctx)
    npt.assert_allclose(t_rel, 0.021, atol=1.5e-3)
    assert 0.0 < sup.GetOutputPort("blend").Eval(ctx)[0] < 1.0
    sup.GetInputPort("pad_probabilities").FixValue(ctx, [0.2, 0.3])
    sim.AdvanceTo(0.06)
    assert sup.GetOutputPort("blend").Eval(ctx)[0] == 1.0
    npt.assert_allclose(sup.GetOutputPort("decision").Eval(ctx)[0], 0.3)
    assert sup.GetOutputPort("opening").Eval(ctx)[0] > 0.0
    sup.GetInputPort("mode").FixValue(ctx, [0.0])
    sim.AdvanceTo(0.07)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.RETREAT
    assert sup.GetOutputPort("decision").Eval(ctx)[0] == 0.0
    assert sup.exit_time(ctx) > t_rel


def test_no_release_on_p_at_t0_before_the_robots_carry():
    sup, ctx, sim = _system()
    sup.GetInputPort("support_probability").FixValue(ctx, [1.0])
    sim.AdvanceTo(0.05)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.HOLD
    assert not sup.state(ctx).armed


def test_timer_baseline():
    sup, ctx, sim = _system(release_rule="timer", timer_s=0.02)
    sim.AdvanceTo(0.02)
    sup.GetInputPort("engaged").FixValue(ctx, [1.0])
    sim.AdvanceTo(0.035)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.HOLD
    sim.AdvanceTo(0.05)
    assert sup.GetOutputPort("phase").Eval(ctx)[0] == Phase.RELEASE

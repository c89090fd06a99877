"""The ConfidenceEstimator LeafSystem: ports, one update, a tiny Simulator."""

import numpy as np
import numpy.testing as npt

from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.confidence.windows import ScalarWindow
from drake_handover.systems.confidence_estimator import ConfidenceEstimator


def _params(**kw):
    base = dict(window=3, dim=2, delta=0.05, noise_std=0.01)
    base.update(kw)
    return ConfidenceParams(**base)


def test_ports():
    s = ConfidenceEstimator(_params(), period=0.01)
    assert [s.get_input_port(i).get_name() for i in range(3)] == [
        "system_state", "agent_state", "valid"]
    sizes = {s.get_output_port(i).get_name(): s.get_output_port(i).size()
             for i in range(s.num_output_ports())}
    assert sizes == {"probability": 1, "estimated_distance": 1,
                     "mean_relative": 2, "measured_distance": 1}


def _step(system, context, x, xe, valid=1.0):
    system.GetInputPort("system_state").FixValue(context, x)
    system.GetInputPort("agent_state").FixValue(context, xe)
    system.GetInputPort("valid").FixValue(context, [valid])
    update = system.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update.get_vector().value())


def test_one_update_matches_the_numerics():
    p = _params()
    s = ConfidenceEstimator(p, period=0.01)
    c = s.CreateDefaultContext()
    ref = ScalarWindow(p)
    samples = [([0.02, 0.0], [0.0, 0.0]), ([0.03, 0.01], [0.0, 0.0]),
               ([0.0, 0.0], [0.0, 0.0]), ([0.1, 0.1], [0.1, 0.09])]
    for k, (x, xe) in enumerate(samples):
        _step(s, c, x, xe)
        ref.update(np.subtract(x, xe))
        assert s.GetOutputPort("probability").Eval(c)[0] == ref.probability
        if k < 2:
            assert ref.probability == 0.0   # window not yet full
    assert ref.probability > 0.99
    npt.assert_allclose(s.GetOutputPort("mean_relative").Eval(c),
                        ref.mean_vector)
    npt.assert_allclose(s.GetOutputPort("measured_distance").Eval(c),
                        [0.01])
    npt.assert_allclose(s.GetOutputPort("estimated_distance").Eval(c),
                        [np.linalg.norm(ref.mean_vector)])


def test_invalid_samples_leave_the_window_unchanged():
    s = ConfidenceEstimator(_params(), period=0.01)
    c = s.CreateDefaultContext()
    _step(s, c, [0.02, 0.0], [0.0, 0.0])
    before = c.get_discrete_state_vector().CopyToVector()
    _step(s, c, [9.0, 9.0], [0.0, 0.0], valid=0.0)
    _step(s, c, [np.nan, 0.0], [0.0, 0.0], valid=1.0)
    npt.assert_array_equal(c.get_discrete_state_vector().CopyToVector(),
                           before)


def test_in_a_simulator_p_rises_once_the_window_fills():
    builder = DiagramBuilder()
    est = builder.AddSystem(ConfidenceEstimator(_params(window=10),
                                                period=0.01))
    x = builder.AddSystem(ConstantVectorSource([0.01, 0.0]))
    xe = builder.AddSystem(ConstantVectorSource([0.0, 0.0]))
    ok = builder.AddSystem(ConstantVectorSource([1.0]))
    builder.Connect(x.get_output_port(), est.get_input_port(0))
    builder.Connect(xe.get_output_port(), est.get_input_port(1))
    builder.Connect(ok.get_output_port(), est.get_input_port(2))
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = est.GetMyContextFromRoot(sim.get_context())
    sim.AdvanceTo(0.085)       # 9 samples (t = 0 .. 0.08)
    assert est.GetOutputPort("probability").Eval(ctx)[0] == 0.0
    sim.AdvanceTo(0.095)       # the 10th
    assert est.GetOutputPort("probability").Eval(ctx)[0] > 0.999

"""NoisySensor: sampling, noise statistics, latency, seeding."""

import numpy as np
import numpy.testing as npt
import pytest

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_handover.systems.sensor import NoisySensor, add_noisy_sensor


def _run(seed, std, period=0.01, t=20.0, latency=0):
    builder = DiagramBuilder()
    src = builder.AddSystem(ConstantVectorSource([1.0, -2.0]))
    sensor = add_noisy_sensor(builder, 2, period, std, "sensor",
                              latency_samples=latency)
    builder.Connect(src.get_output_port(), sensor.get_input_port(0))
    log = LogVectorOutput(sensor.GetOutputPort("measured"), builder,
                          publish_period=period)
    diagram = builder.Build()
    sim = Simulator(diagram)
    diagram.SetRandomContext(sim.get_mutable_context(), RandomGenerator(seed))
    sim.AdvanceTo(t)
    return log.FindLog(sim.get_context()).data()[:, 1:]


def test_noise_mean_and_std_match():
    data = _run(1, [0.1, 0.02], t=40.0)
    npt.assert_allclose(data.mean(axis=1), [1.0, -2.0], atol=0.01)
    npt.assert_allclose(data.std(axis=1), [0.1, 0.02], rtol=0.05)
    # Consecutive samples are independent draws.
    a = data[0] - 1.0
    assert abs(np.corrcoef(a[:-1], a[1:])[0, 1]) < 0.06


def test_same_seed_same_numbers():
    npt.assert_array_equal(_run(4, 0.1, t=1.0), _run(4, 0.1, t=1.0))
    assert not np.array_equal(_run(4, 0.1, t=1.0), _run(5, 0.1, t=1.0))


def test_zero_noise_is_exact_and_latency_delays():
    data = _run(0, 0.0, t=0.2)
    npt.assert_array_equal(data[:, -1], [1.0, -2.0])
    s = NoisySensor(1, 0.1, 0.0, latency_samples=2)
    c = s.CreateDefaultContext()
    s.GetInputPort("noise").FixValue(c, [0.0])
    seen = []
    for v in [1.0, 2.0, 3.0, 4.0]:
        s.GetInputPort("true_value").FixValue(c, [v])
        c.SetDiscreteState(
            s.EvalUniquePeriodicDiscreteUpdate(c).get_vector().value())
        seen.append((s.GetOutputPort("measured").Eval(c)[0],
                     s.GetOutputPort("valid").Eval(c)[0]))
    assert seen == [(0.0, 0.0), (0.0, 0.0), (1.0, 1.0), (2.0, 1.0)]


@pytest.mark.parametrize("kwargs", [dict(size=0, period=0.1, noise_std=0.1),
                                    dict(size=1, period=0.0, noise_std=0.1),
                                    dict(size=1, period=0.1, noise_std=-1.0)])
def test_bad_arguments(kwargs):
    with pytest.raises(ValueError, match="allowed"):
        NoisySensor(**kwargs)

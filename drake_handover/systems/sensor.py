"""`NoisySensor`: a sampled, zero-order-hold measurement with Gaussian noise.

measured_k = true(t_k) + noise_std * w_k,  w_k ~ N(0, I),  t_k = offset + k T.

The noise w comes through a Gaussian *random input port*, fed by a Drake
`RandomSource` (`add_noisy_sensor` wires both), so every draw is seeded by
`diagram.SetRandomContext(context, RandomGenerator(seed))`: same seed, same
numbers.  An optional latency of whole samples delays what is output.  Used
by the 1-D example and, for the robots' forward-kinematics noise, by the
dual-arm world.
"""

from __future__ import annotations

import numpy as np

from pydrake.common import RandomDistribution
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import RandomSource


class NoisySensor(LeafSystem):
    """Samples `true_value` every `period` and holds true + noise.

    Input ports:
      true_value (size): the true signal.
      noise (size): standard normal samples (a kGaussian random input port).
    Output ports:
      measured (size): the held measurement (zeros before the first sample).
      valid (1): 1 once a measurement has been output, else 0.
    """

    def __init__(self, size: int, period: float, noise_std,
                 offset: float = 0.0, latency_samples: int = 0):
        super().__init__()
        if size < 1:
            raise ValueError(f"size = {size!r} is out of range; allowed: >= 1")
        if not period > 0:
            raise ValueError(f"period = {period!r} is out of range; "
                             "allowed: > 0")
        std = np.broadcast_to(np.asarray(noise_std, dtype=float),
                              (size,)).copy()
        if np.any(~np.isfinite(std)) or np.any(std < 0):
            raise ValueError(f"noise_std = {noise_std!r} is out of range; "
                             "allowed: finite and >= 0")
        if latency_samples < 0:
            raise ValueError(f"latency_samples = {latency_samples!r} is out "
                             "of range; allowed: >= 0")
        self._size = size
        self._std = std
        self._latency = int(latency_samples)
        self.period = period
        self.offset = offset
        self.DeclareVectorInputPort("true_value", size)
        self.DeclareVectorInputPort("noise", size,
                                    RandomDistribution.kGaussian)
        # State: [held measurement (size), valid, FIFO of latency samples,
        #         number of samples taken].
        n_state = size + 1 + self._latency * size + 1
        self._xd = self.DeclareDiscreteState(n_state)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._sample)
        self.DeclareVectorOutputPort("measured", size, self._calc_measured,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid,
                                     prerequisites_of_calc={self.xd_ticket()})

    @property
    def noise_std(self) -> np.ndarray:
        return self._std.copy()

    def _sample(self, context, discrete_state):
        n, L = self._size, self._latency
        x = context.get_discrete_state(self._xd).value().copy()
        new = (self.get_input_port(0).Eval(context)
               + self._std * self.get_input_port(1).Eval(context))
        taken = x[-1] + 1
        if L:
            fifo = x[n + 1:n + 1 + L * n].reshape(L, n)
            out = fifo[0].copy()
            fifo = np.vstack([fifo[1:], new])
            x[n + 1:n + 1 + L * n] = fifo.ravel()
        else:
            out = new
        if taken > L:
            x[:n] = out
            x[n] = 1.0
        x[-1] = taken
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)

    def _calc_measured(self, context, output: BasicVector):
        output.SetFromVector(
            context.get_discrete_state(self._xd).value()[:self._size])

    def _calc_valid(self, context, output: BasicVector):
        output.SetAtIndex(
            0, context.get_discrete_state(self._xd).value()[self._size])


def add_noisy_sensor(builder: DiagramBuilder, size: int, period: float,
                     noise_std, name: str, offset: float = 0.0,
                     latency_samples: int = 0) -> NoisySensor:
    """Add a NoisySensor and the RandomSource that feeds its noise port.

    The RandomSource draws a new N(0, I) sample every `period`; it is seeded
    with the rest of the diagram by `diagram.SetRandomContext`.
    """
    sensor = builder.AddNamedSystem(
        name, NoisySensor(size, period, noise_std, offset, latency_samples))
    source = builder.AddNamedSystem(
        f"{name}_noise", RandomSource(RandomDistribution.kGaussian, size,
                                      period))
    builder.Connect(source.get_output_port(0), sensor.get_input_port(1))
    return sensor

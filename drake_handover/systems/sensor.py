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

from drake_handover.errors import fail


class NoisySensor(LeafSystem):
    """Samples `true_value` every `period` and holds true + noise.

    Input ports:
      true_value (size): the true signal.
      noise (size): standard normal samples (a kGaussian random input port).
    Output ports:
      measured (size): the held measurement (zeros before the first sample).
      valid (1): 1 once a measurement has been output, else 0.
    State: one discrete group, named slices `layout`: measured (size),
    valid (1), fifo (latency_samples * size, oldest first), taken (1, the
    number of samples taken).
    """

    def __init__(self, size: int, period: float, noise_std,
                 offset: float = 0.0, latency_samples: int = 0):
        super().__init__()
        if size < 1:
            fail("size", size, ">= 1")
        if not period > 0:
            fail("period", period, "> 0")
        std = np.broadcast_to(np.asarray(noise_std, dtype=float),
                              (size,)).copy()
        if np.any(~np.isfinite(std)) or np.any(std < 0):
            fail("noise_std", noise_std, "finite and >= 0")
        if latency_samples < 0:
            fail("latency_samples", latency_samples, ">= 0")
        self._size = size
        self._std = std
        self._latency = int(latency_samples)
        self.period = period
        self.offset = offset
        fifo = self._latency * size
        self.layout = {"measured": slice(0, size),
                       "valid": slice(size, size + 1),
                       "fifo": slice(size + 1, size + 1 + fifo),
                       "taken": slice(size + 1 + fifo, size + 2 + fifo)}
        self._true_value = self.DeclareVectorInputPort("true_value", size)
        self._noise = self.DeclareVectorInputPort(
            "noise", size, RandomDistribution.kGaussian)
        self._xd = self.DeclareDiscreteState(size + 2 + fifo)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._sample)
        state_only = {self.discrete_state_ticket(self._xd)}
        self.DeclareVectorOutputPort("measured", size, self._calc_measured,
                                     prerequisites_of_calc=state_only)
        self.DeclareVectorOutputPort("valid", 1, self._calc_valid,
                                     prerequisites_of_calc=state_only)

    @property
    def noise_std(self) -> np.ndarray:
        return self._std.copy()

    def _sample(self, context, discrete_state):
        n, L, at = self._size, self._latency, self.layout
        x = context.get_discrete_state(self._xd).value().copy()
        new = (self._true_value.Eval(context)
               + self._std * self._noise.Eval(context))
        taken = x[at["taken"]][0] + 1
        if L:
            fifo = x[at["fifo"]].reshape(L, n)
            out = fifo[0].copy()
            x[at["fifo"]] = np.vstack([fifo[1:], new]).ravel()
        else:
            out = new
        if taken > L:
            x[at["measured"]] = out
            x[at["valid"]] = 1.0
        x[at["taken"]] = taken
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x)

    def _calc_measured(self, context, output: BasicVector):
        output.SetFromVector(
            context.get_discrete_state(self._xd).value()[
                self.layout["measured"]])

    def _calc_valid(self, context, output: BasicVector):
        output.SetFromVector(
            context.get_discrete_state(self._xd).value()[self.layout["valid"]])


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
    builder.Connect(source.get_output_port(0), sensor.GetInputPort("noise"))
    return sensor

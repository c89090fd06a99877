"""`PadHistory`: the pads' forward kinematics at the mocap sample's own time.

The mocap reports a sample taken `latency` seconds before it is output
(`systems/mocap.py`: a zero-order hold of the sample taken
round(latency_s * rate_hz) periods earlier).  Eq. (8) compares the system's
state with the agent's *at the same time*; comparing the mocap's grab
points with the pads' FK *now* opens a gap of carry speed x latency (4 mm
at 0.2 m/s and 20 ms, against delta = 5 mm).  This system keeps a short
history of its input and outputs it delayed:

* one periodic update every `period` (the mocap's period, same offset)
  writes the input into a ring of S = floor(delay / period) + 2 samples,
  over the oldest one (the ring's head moves; nothing is shifted);
* the output ``delayed`` is, from the state only, the newest sample delayed
  by `delay` seconds: with lambda = delay / period, i = floor(lambda) and
  f = lambda - i, delayed = (1 - f) s[i] + f s[i + 1], s[j] the sample j
  ticks before the newest (linear interpolation between ticks; exact for a
  whole number of periods).

Ticking with the mocap, its output at a tick is the input of the previous
tick delayed by `delay`, as the mocap's output is its previous tick's
sample delayed by its latency: with delay = the mocap's latency the two
are aligned exactly, whatever the pipeline.  An initialization event fills
the ring with the input at t = 0 (no false history before the start).

Ports: input ``positions`` (n), output ``delayed`` (n).  State: two groups,
``history`` (S * n ring slots, then the head: the slot of the newest) and
``delayed`` (n, the output, computed by the update that moves the ring).
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.systems.framework import LeafSystem

from drake_handover.errors import fail


class PadHistory(LeafSystem):
    """The input delayed by `delay` seconds, sampled every `period`."""

    def __init__(self, size: int, period: float, delay: float,
                 offset: float = 0.0):
        super().__init__()
        if not (isinstance(size, int) and size >= 1):
            fail("size", size, "an integer >= 1")
        if not period > 0:
            fail("period", period, "> 0")
        if not (delay >= 0 and math.isfinite(delay)):
            fail("delay", delay, "a finite number >= 0")
        self._size = size
        lam = delay / period
        # Whole periods within 1e-9 of an integer are exact (no blend).
        i = int(math.floor(lam + 1e-9))
        f = lam - i
        self._i, self._f = i, (f if f > 1e-9 else 0.0)
        self._slots = self._i + 2
        self._input = self.DeclareVectorInputPort("positions", size)
        # The ring's slots and its head (the slot of the newest sample).
        self._history = self.DeclareDiscreteState(self._slots * size + 1)
        # The delayed value, computed by the update that moves the ring:
        # the output is this group itself, in C++ (no Python call to read).
        self._delayed = self.DeclareDiscreteState(size)
        # Both groups as plain ints for the per-tick writes.
        self._history_i = int(self._history)
        self._delayed_i = int(self._delayed)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._shift)
        self.DeclareInitializationDiscreteUpdateEvent(self._fill)
        self.DeclareStateOutputPort("delayed", self._delayed)

    @property
    def slots(self) -> int:
        """S, the number of samples kept."""
        return self._slots

    def _fill(self, context, discrete_state):
        u = self._input.Eval(context)
        discrete_state.get_mutable_vector(self._history).SetFromVector(
            np.r_[np.tile(u, self._slots), 0.0])
        discrete_state.get_mutable_vector(self._delayed).SetFromVector(u)

    def _shift(self, context, discrete_state):
        # Drake starts the update from the current state: only the oldest
        # slot (the new head) and the head are written, then the delayed
        # value of the new ring.
        n, S = self._size, self._slots
        ring = discrete_state.get_mutable_vector(
            self._history_i).get_mutable_value()
        head = (int(ring[-1]) - 1) % S
        ring[head * n:(head + 1) * n] = self._input.Eval(context)
        ring[-1] = head
        discrete_state.set_value(self._delayed_i, self._delayed_value(ring))

    def _delayed_value(self, ring) -> np.ndarray:
        """The newest sample of `ring` (the history group) delayed by
        `delay`: (1 - f) s[i] + f s[i + 1] (module doc)."""
        n, i, f, S = self._size, self._i, self._f, self._slots
        j = (int(ring[-1]) + i) % S
        value = ring[j * n:(j + 1) * n]
        if f:
            j = (j + 1) % S
            value = (1.0 - f) * value + f * ring[j * n:(j + 1) * n]
        return value

"""`PadConfidenceEstimator`: eq. (8) per pad, combined for eq. (9).

The 6-D criterion (both pads stacked against both grab points) cannot tell
which pad is still open: its P can pass delta_p while one pad is in contact
and the other 5 mm off.  Here each pad i has its own criterion: d = 3, its
own window (a `windows.ScalarWindow`, or the trend model's window), its own
validity (the mocap's per-marker ``valid``) and its own P_i.  The value the
selector decides on is

    P = min_i P_i,

so that eq. (9) with hysteresis reads: enter contact when BOTH pads are
confident (min P_i > delta_p), leave it only when at least one pad is
confidently open (min P_i <= delta_p_exit, with delta_p_exit small).  A pad
whose samples drop out keeps its held P_i (no evidence either way;
`drake_handover.windows`).

Input ports:
  system_state (3 k): the pads' positions [pad_0 xyz, ..., pad_{k-1} xyz].
  agent_state (3 k): the grab points, in the same order.
  valid (k): > 0.5 where that pad's grab point may be used.
Output ports (slices of the state only):
  probability (1): min_i P_i, the value the selector decides on.
  probabilities (k): P_i.
  estimated_distance (1): max_i of the pads' distance estimates.
  mean_relative (3 k): the window-mean relative vectors, stacked.
  measured_distance (1): max_i ||x_i - x^e_i|| of each pad's latest valid
    sample (NaN before any), the input of the eq. (2) baselines: contact iff
    both pads are within delta.
State: one group per pad, ``pad_i``, in that window's layout.
"""

from __future__ import annotations

import math

import numpy as np

from pydrake.systems.framework import BasicVector, LeafSystem

from drake_handover.confidence import ConfidenceParams
from drake_handover.errors import fail
from drake_handover.systems.confidence_estimator import (
    declare_update_and_outputs)
from drake_handover.windows import make_window

#: The dimension of one pad's relative vector.
PAD_DIM = 3


class PadConfidenceEstimator(LeafSystem):
    """P_i of eq. (8) for each of k pads (d = 3) and their minimum."""

    def __init__(self, params: ConfidenceParams, period: float,
                 pads: int = 2, offset: float = 0.0):
        super().__init__()
        if params.dim != PAD_DIM:
            fail("dim (d)", params.dim, f"{PAD_DIM} (one pad)")
        if not (isinstance(pads, int) and pads >= 1):
            fail("pads", pads, "an integer >= 1")
        if not period > 0:
            fail("period", period, "> 0")
        self._params, self._pads = params, pads
        self._windows = [make_window(params)[0] for _ in range(pads)]
        self._layout = make_window(params)[1]
        n = PAD_DIM * pads
        self._system_state = self.DeclareVectorInputPort("system_state", n)
        self._agent_state = self.DeclareVectorInputPort("agent_state", n)
        self._valid = self.DeclareVectorInputPort("valid", pads)
        self._groups = [self.DeclareDiscreteState(w.get_state())
                        for w in self._windows]
        declare_update_and_outputs(
            self, self._groups, period, offset, self._update,
            (("probability", 1, self._calc_probability),
             ("probabilities", pads, self._calc_probabilities),
             ("estimated_distance", 1, self._calc_estimate),
             ("mean_relative", n, self._calc_mean),
             ("measured_distance", 1, self._calc_measured)))

    @property
    def params(self) -> ConfidenceParams:
        return self._params

    def _update(self, context, discrete_state):
        rel = self._system_state.Eval(context) - self._agent_state.Eval(
            context)
        valid = self._valid.Eval(context)
        t = context.get_time()
        for i, (w, g) in enumerate(zip(self._windows, self._groups)):
            w.set_state(context.get_discrete_state(g).value())
            w.update(rel[PAD_DIM * i:PAD_DIM * (i + 1)], valid[i] > 0.5, t)
            discrete_state.get_mutable_vector(g).SetFromVector(w.get_state())

    def _values(self, context, name):
        return [context.get_discrete_state(g).value()[self._layout[name]]
                for g in self._groups]

    def _calc_probability(self, context, output: BasicVector):
        output.SetAtIndex(0, min(v[0] for v in self._values(
            context, "probability")))

    def _calc_probabilities(self, context, output: BasicVector):
        output.SetFromVector(np.concatenate(self._values(context,
                                                         "probability")))

    def _calc_estimate(self, context, output: BasicVector):
        output.SetAtIndex(0, _max_or_nan(v[0] for v in self._values(
            context, "estimate")))

    def _calc_mean(self, context, output: BasicVector):
        means = [s / max(c[0], 1.0) for s, c in zip(
            self._values(context, "sum_x"), self._values(context, "count"))]
        output.SetFromVector(np.concatenate(means))

    def _calc_measured(self, context, output: BasicVector):
        output.SetAtIndex(0, _max_or_nan(v[0] for v in self._values(
            context, "last_distance")))


def _max_or_nan(values) -> float:
    """max of the values; NaN if any is NaN (a pad not yet seen)."""
    values = list(values)
    return math.nan if any(math.isnan(v) for v in values) else max(values)

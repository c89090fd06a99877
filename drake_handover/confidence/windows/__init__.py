"""The sliding windows of eq. (8): the last T_k valid relative vectors and
their running sums, from which `confidence.probability_from_sums` gives P.

* `bank.WindowBank`: n independent windows vectorised over numpy arrays
  (the Monte Carlo, n = seeds).
* `scalar.ScalarWindow`: one window in plain Python floats (what the Drake
  estimators run at every sample), the same semantics.
* `layout.state_layout`: the named slices of one window's flat state,
  shared by both (their `get_state` / `set_state` are interchangeable).
* `make_window` / `make_bank`: the window(s) of a model (the trend
  model's are in `drake_handover.confidence.trend`).

The window holds the last T_k *valid* samples: a NaN or invalid sample is
skipped, never zero-filled.  Dropouts are no evidence either way: a window
that is not full reports P held at its last full-window value (`held`; 0
before the first); with ``max_gap`` > 0 a window that has seen no valid
sample for ``max_gap`` updates is emptied (stale) and refills, P held; with
``drift_var`` > 0 it is kept and its P decays by the staleness law
(`confidence.inflated_variance`, `gap` = updates since the newest accepted
sample).  The optional median gate, its restart after ceil(T_k / 2)
rejections in a row (from those rejected samples, the "streak") and the
O(1) running sums (re-summed from the buffer every T_k pushes) are
described in `drake_handover.confidence.probability`.

Layer: numerics (numpy/scipy; no Drake).
"""

from __future__ import annotations

from drake_handover.confidence.probability import ConfidenceParams
from drake_handover.confidence.windows.bank import WindowBank
from drake_handover.confidence.windows.layout import state_layout
from drake_handover.confidence.windows.scalar import ScalarWindow

__all__ = ["ScalarWindow", "WindowBank", "make_bank", "make_window",
           "state_layout"]


def make_window(params: ConfidenceParams):
    """The scalar window of `params.model`: ScalarWindow, or the trend
    model's `trend.ScalarTrendWindow`; (window, its state layout)."""
    if params.model == "trend":
        from drake_handover.confidence.trend import (ScalarTrendWindow, trend_layout,
                                          trend_params)
        tp = trend_params(params)
        return ScalarTrendWindow(params), trend_layout(tp.window, tp.dim)
    return ScalarWindow(params), state_layout(params)


def make_bank(params: ConfidenceParams, n: int, with_probability=True):
    """n windows of `params.model` (WindowBank or trend.TrendBank); both
    take `update(rel, valid)`, the trend bank also the sample time t."""
    if params.model == "trend":
        from drake_handover.confidence.trend import TrendBank, trend_params
        return TrendBank(trend_params(params), n)
    return WindowBank(params, n, with_probability=with_probability)
